#!/usr/bin/env bash
# Wall time of short IR-GAIL runs with 10 and with 40 discriminator steps per iteration,
# interleaved (bench/disc_setting_cost.sh with `updates`).
#   bench/disc_steps_cost.sh BIN EXPERIMENT_DIR [REPEATS]
set -euo pipefail
exec "$(dirname "$0")/disc_setting_cost.sh" "$1" "$2" "updates=10 updates=40" "${3:-3}"
