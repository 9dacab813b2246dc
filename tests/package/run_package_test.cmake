# The package test (ctest "package"): installs the build tree BUILD_DIR into a
# fresh prefix under WORK_DIR, checks the installed layout and that the
# installed executable finds its data under the prefix (never the sources),
# builds the consumer project SOURCE_DIR/tests/package against the prefix with
# find_package(safeqp), and compares the consumer's filter evaluations with
# the installed `safeqp qp --json` on the same installed scenario.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P run_package_test.cmake
cmake_minimum_required(VERSION 3.19)  # string(JSON)
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_package_test.cmake: -D${var}=... is required")
  endif()
endforeach()

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "failed (${code}): ${cmd}\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

set(data ${prefix}/share/safeqp)
foreach(f bin/safeqp include/safeqp/core/safety_filter.h include/safeqp/core/version.h
          include/safeqp/io/scenario_loader.h lib/cmake/safeqp/safeqpConfig.cmake
          lib/cmake/safeqp/safeqpConfigVersion.cmake lib/cmake/safeqp/safeqpTargets.cmake
          share/safeqp/scenarios/paper/sec6b.yaml share/safeqp/scenarios/models/crazyflie.yaml
          share/safeqp/tools/plot_trace.py share/safeqp/tools/trace_common.py)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()
# Bash completion always; the man page when the build made one (help2man found).
set(shipped share/bash-completion/completions/safeqp share/safeqp/tools/sweep_table.py)
if(EXISTS ${BUILD_DIR}/apps/safeqp.1)
  list(APPEND shipped share/man/man1/safeqp.1)
endif()
foreach(f IN LISTS shipped)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()

# The installed executable's default folders are the installed data.
run(${prefix}/bin/safeqp reproduce --help)
string(FIND "${run_out}" "${data}/scenarios" at)
if(at LESS 0)
  message(FATAL_ERROR "installed `safeqp reproduce --help` does not default to ${data}:\n${run_out}")
endif()
foreach(folder scenarios tools identification)
  string(FIND "${run_out}" "=${SOURCE_DIR}/${folder}" at)
  if(NOT at LESS 0)
    message(FATAL_ERROR "installed `safeqp reproduce --help` names the source tree:\n${run_out}")
  endif()
endforeach()

# A consumer built against the prefix only.
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/package -B ${WORK_DIR}/consumer
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
# Installed scenarios (their actuation model files resolved in the installed tree).
set(compared 0)
# Compares the value at the JSON path ARGN of ${json} (safeqp qp) and ${consumer}:
# numbers as doubles (EQUAL), the rest as text.
macro(compare_field)
  string(JSON want GET "${json}" ${ARGN})
  string(JSON got GET "${consumer}" ${ARGN})
  string(JSON want_type TYPE "${json}" ${ARGN})
  set(same FALSE)
  if(want_type STREQUAL "NUMBER")
    if(want EQUAL got)
      set(same TRUE)
    endif()
  elseif(want STREQUAL got)
    set(same TRUE)
  endif()
  if(NOT same)
    string(REPLACE ";" "." where "${ARGN}")
    message(FATAL_ERROR "${scenario}: ${where}: consumer ${got}, safeqp qp ${want}")
  endif()
  math(EXPR compared "${compared} + 1")
endmacro()
foreach(scenario ${data}/scenarios/paper/sec6b.yaml ${data}/scenarios/more/circle8.yaml)
  run(${WORK_DIR}/consumer/safeqp_consumer ${scenario})
  set(consumer "${run_out}")
  run(${prefix}/bin/safeqp qp ${scenario} --json)
  set(json "${run_out}")

  # The consumer's evaluations are qp's: every field compared after reading both
  # texts with the same JSON reader; numbers as doubles (EQUAL), since the
  # consumer writes its JSON with nlohmann-json ("0.0" where safeqp writes "0").
  string(JSON nf LENGTH "${json}" filters)
  string(JSON nf_consumer LENGTH "${consumer}" filters)
  if(nf LESS 1 OR NOT nf EQUAL nf_consumer)
    message(FATAL_ERROR "${scenario}: consumer: ${nf_consumer} filters, safeqp qp: ${nf}")
  endif()
  math(EXPR nf_last "${nf} - 1")
  foreach(f RANGE ${nf_last})
    string(JSON na LENGTH "${json}" filters ${f} agents)
    string(JSON na_consumer LENGTH "${consumer}" filters ${f} agents)
    if(NOT na EQUAL na_consumer)
      message(FATAL_ERROR "${scenario}: filter ${f}: consumer ${na_consumer} agents, safeqp qp ${na}")
    endif()
    math(EXPR na_last "${na} - 1")
    foreach(a RANGE ${na_last})
      foreach(field agent status d)
        compare_field(filters ${f} agents ${a} ${field})
      endforeach()
      string(JSON nv LENGTH "${json}" filters ${f} agents ${a} v_star)
      math(EXPR nv_last "${nv} - 1")
      foreach(k RANGE ${nv_last})
        compare_field(filters ${f} agents ${a} v_star ${k})
      endforeach()
    endforeach()
  endforeach()
endforeach()
if(EXISTS ${BUILD_DIR}/identification)
  string(JSON passes GET "${consumer}" verify passes)
  if(NOT passes STREQUAL "ON")
    message(FATAL_ERROR "consumer: the installed Crazyflie model does not verify (${passes})")
  endif()
endif()
message(STATUS "package test: ${compared} fields agree with safeqp qp --json")
