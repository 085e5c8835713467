#!/usr/bin/env bash
# Walks a binary's flags with impossible values and checks that each is refused the way a new
# user needs: exit 2 or 1 (not one of CLI11's own codes, not a signal, not a hang) and a
# message naming the flag, with no absurd numbers in it (e.g. a double's maximum written out
# in 300 digits).
#
#   check_refusals.sh BINARY TABLE
#
# TABLE rows: `SCOPE | FLAG | ARGS...`, SCOPE "-" for the top-level command or a subcommand's
# name; FLAG is what the message must name; ARGS are the command line (split like shell words,
# no quoting; '' stands for an empty argument). '#' starts a comment. Every flag that BINARY
# --help (and SUBCOMMAND --help) lists must have a row, so a new flag without a check fails
# this test. A row `include OTHER.refusals SCOPE` stands for OTHER's SCOPE rows whose flags
# BINARY --help lists, run at BINARY's top level (their leading SCOPE word dropped): for a
# binary that takes another's flags (learner_bench has lander-train train's PPO flags), so
# one table holds each flag's cases.
set -uo pipefail

binary=$1
table=$2
name=$(basename "$binary")
failures=0
rows=0
declare -A covered

flags_of() {  # help text on stdin -> one flag per line
  grep -oE '^ +(-[A-Za-z], *)?--[A-Za-z0-9-]+' | grep -oE -- '--[A-Za-z0-9-]+' |
    grep -vxE -- '--help|--version'
}

# The table's rows with its includes expanded.
expand_table() {
  local line file scope flag args top_flags
  top_flags=$("$binary" --help 2>&1 | flags_of)
  while IFS= read -r line; do
    if [[ "$line" =~ ^include[[:space:]]+([^[:space:]]+)[[:space:]]+([^[:space:]]+) ]]; then
      file="$(dirname "$table")/${BASH_REMATCH[1]}"
      scope=${BASH_REMATCH[2]}
      [[ -r "$file" ]] || { echo "- | $file | missing-included-table"; continue; }
      while IFS='|' read -r s flag args; do
        [[ "$(echo $s)" == "$scope" ]] || continue
        flag=$(echo $flag)
        grep -qxF -- "$flag" <<<"$top_flags" || continue
        args=$(echo $args)
        echo "- | $flag | ${args#"$scope" }"
      done < <(sed 's/#.*//' "$file" | grep -v '^[[:space:]]*$')
    else
      echo "$line"
    fi
  done <"$table"
}

while IFS= read -r line; do
  line=${line%%#*}
  [[ -z "${line// }" ]] && continue
  IFS='|' read -r scope flag args <<<"$line"
  scope=$(echo $scope)
  flag=$(echo $flag)
  read -ra argv <<<"$args"
  for i in "${!argv[@]}"; do [[ "${argv[$i]}" == "''" ]] && argv[$i]=""; done
  covered["$scope $flag"]=1
  rows=$((rows + 1))
  output=$(timeout 20 "$binary" "${argv[@]}" </dev/null 2>&1)
  rc=$?
  problem=""
  if ((rc == 0)); then
    problem="exit 0"
  elif ((rc == 124)); then
    problem="no answer within 20 s"
  elif ((rc >= 128)); then
    problem="killed by signal $((rc - 128))"
  elif ((rc != 1 && rc != 2)); then
    problem="exit $rc: a refusal exits 2 (bad flags) or 1 (a value refused after parsing, e.g. an unreadable file)"
  elif ! grep -qF -- "$flag" <<<"$output"; then
    problem="message does not name $flag"
  elif grep -qE '[0-9]{30}' <<<"$output"; then
    problem="message holds an absurd number"
  fi
  if [[ -n "$problem" ]]; then
    failures=$((failures + 1))
    echo "FAIL $name ${argv[*]}: $problem (exit $rc)"
    echo "$output" | head -5 | sed 's/^/    /'
  else
    echo "ok   $name ${argv[*]}: $(head -1 <<<"$output")"
  fi
done < <(expand_table)

# Every flag the help lists needs a row.
scopes=("-")
mapfile -t subcommands < <("$binary" --help 2>&1 | sed -n '/^Subcommands:/,$p' | grep -oE '^  [a-z-]+' | tr -d ' ')
scopes+=("${subcommands[@]}")
for scope in "${scopes[@]}"; do
  if [[ "$scope" == "-" ]]; then help=$("$binary" --help 2>&1); else help=$("$binary" "$scope" --help 2>&1); fi
  # A subcommand's help repeats the top-level flags; those are covered at the top level.
  while read -r flag; do
    [[ -z "$flag" ]] && continue
    if [[ -z "${covered["$scope $flag"]:-}" && -z "${covered["- $flag"]:-}" ]]; then
      failures=$((failures + 1))
      echo "FAIL $name: flag $flag (${scope/-/top level}) has no row in $(basename "$table")"
    fi
  done < <(flags_of <<<"$help")
done

echo "$name: $rows refusals checked, $failures failure(s)"
((failures == 0))
