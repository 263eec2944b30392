#!/usr/bin/env bash
# The dispatch of `taskgeo`: an unknown subcommand is named in a one-line
# error; --help lists every subcommand, the deep-RL ones (handed over to
# taskgeo-rl) included; without taskgeo-rl beside it, train says so.
set -u
taskgeo="$1"
source "$(dirname "$0")/common.bash"

expect_error_naming frobnicate frobnicate --lambda 0.1,0.2
expect_error_naming "unknown subcommand" frobnicate
help=$("$taskgeo" --help) || fail "--help exited $?"
for name in solve friction metric-field geodesic curriculum anneal train sweep; do
  printf '%s\n' "$help" | grep -Eq "^  $name " || fail "--help does not list $name"
done
echo "ok: --help lists every subcommand"
if [ ! -x "$(dirname "$taskgeo")/taskgeo-rl" ]; then
  expect_error_naming taskgeo-rl train --env pendulum
  expect_error_naming TASKGEO_BUILD_RL sweep config.json
fi
