# bash completion for safeqp (installed as share/bash-completion/completions/safeqp).
# Static lists of subcommands and options, kept equal to `safeqp --help` and
# `safeqp SUBCOMMAND --help` by the test cli_conventions (tests/test_cli_conventions.py).
# Use without installing: source tools/safeqp-completion.bash

_safeqp_commands="qp map run reproduce verify identify replay sweep merge bench compare"

# Options of each subcommand (-h,--help for every one).
_safeqp_options() {
  case "$1" in
    qp) echo "--set --json" ;;
    map) echo "-o --output --set --filter --grid --json" ;;
    run) echo "-o --output --set --filter --record-every --threads --json" ;;
    reproduce) echo "-o --output --scenarios --tools --identification --no-plots" ;;
    verify) echo "--json --dc-tolerance --xi-fraction" ;;
    identify) echo "-o --output --report --json" ;;
    replay) echo "-o --output --json --model" ;;
    sweep) echo "-o --output --set -j --jobs --threads --shard --csv --traces --decimate -q --quiet" ;;
    merge) echo "-o --output --csv" ;;
    bench) echo "-o --output --compare --against --resolution --confidence --rounds --repetitions --scenarios --only --threshold" ;;
    compare) echo "--abs --rel --tol --json --all" ;;
  esac
  echo "-h --help"
}

_safeqp() {
  local cur prev cmd i
  COMPREPLY=()
  cur=${COMP_WORDS[COMP_CWORD]}
  prev=${COMP_WORDS[COMP_CWORD-1]}
  cmd=""
  for ((i = 1; i < COMP_CWORD; i++)); do
    case " $_safeqp_commands " in
      *" ${COMP_WORDS[i]} "*) cmd=${COMP_WORDS[i]}; break ;;
    esac
  done
  if [[ -z $cmd ]]; then
    COMPREPLY=($(compgen -W "$_safeqp_commands -h --help --version" -- "$cur"))
    return 0
  fi
  case "$prev" in
    -o|--output|--csv|--compare|--against|--report)
      COMPREPLY=($(compgen -f -- "$cur")); return 0 ;;
    --traces|--scenarios|--tools|--identification)
      COMPREPLY=($(compgen -d -- "$cur")); return 0 ;;
    --set|--filter|--grid|--record-every|--threads|-j|--jobs|--shard|--decimate|--abs|--rel|--tol|\
    --dc-tolerance|--xi-fraction|--model|--resolution|--confidence|--rounds|--repetitions|--only|\
    --threshold)
      return 0 ;;  # A value of the user's choice.
  esac
  if [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "$(_safeqp_options "$cmd")" -- "$cur"))
    return 0
  fi
  # Positional arguments: scenario, sweep, model and config files (YAML), or result files (HDF5).
  case "$cmd" in
    merge|compare) COMPREPLY=($(compgen -f -X '!*.h5' -- "$cur")) ;;
    *) COMPREPLY=($(compgen -f -X '!*.@(yaml|yml)' -- "$cur")) ;;
  esac
  COMPREPLY+=($(compgen -d -- "$cur"))
  return 0
}

complete -F _safeqp -o filenames safeqp
