# Writes the man page safeqp.1 with help2man: the top-level `safeqp --help`,
# then a SUBCOMMANDS section holding each subcommand's `--help`.
# Defaults that name the build's source tree (reproduce's data folders) name
# the installed data folder instead.
# Usage: cmake -DSAFEQP=<exe> -DHELP2MAN=<help2man> -DOUT=<safeqp.1>
#          -DSOURCE_DIR=<source tree> -DDATA_DIR=<installed share/safeqp> -P man_page.cmake
execute_process(COMMAND ${SAFEQP} --help OUTPUT_VARIABLE top RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${SAFEQP} --help failed (${rc})")
endif()
# Subcommand names: the first word of each line after "Subcommands:" (CLI11's layout).
string(REGEX REPLACE ".*[Ss]ubcommands:\n" "" listing "${top}")
string(REGEX MATCHALL "\n?  [a-z][a-z0-9_-]*" names "\n${listing}")
set(include "[SUBCOMMANDS]\n")
foreach(name IN LISTS names)
  string(STRIP "${name}" name)
  execute_process(COMMAND ${SAFEQP} ${name} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${SAFEQP} ${name} --help failed (${rc})")
  endif()
  # The usage line names the program, not the build's path to it.
  string(REPLACE "${SAFEQP}" "safeqp" help "${help}")
  string(REPLACE "${SOURCE_DIR}/" "${DATA_DIR}/" help "${help}")
  # roff: a backslash is \e, and a line must not start with a control character.
  string(REPLACE "\\" "\\e" help "${help}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" help "${help}")
  string(APPEND include ".SS \"safeqp ${name}\"\n.nf\n${help}.fi\n")
endforeach()
get_filename_component(dir "${OUT}" DIRECTORY)
set(inc "${dir}/safeqp_man_include.h2m")
file(WRITE "${inc}" "${include}")
execute_process(
  COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1
    "--name=QP safety filters (conventional, RP, RPRF) for multi-agent systems"
    --include=${inc} --output=${OUT} ${SAFEQP}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "help2man failed (${rc})")
endif()
