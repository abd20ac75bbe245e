#!/usr/bin/env bash
# Tuning drives of randomised cars (velest-sim drive --vary: wheel radii +-2 % per wheel, mass, CoG, yaw
# inertia, tyre friction and stiffness, temperatures, IMU mounting, sensor noise, steering offset), on which
# the MKF's wheel-radius learning ([mkf] wheel_radius_*, tools/eval/README.md "Wheel radii") was chosen: the
# 24 tuning drives of tools/reproduce.sh step 4b have the car file's radii and cannot tell a radius estimate
# from noise. Seeds 8101-8117 (none reserved, none a dataset seed) without 8114, a spin to 142 degrees of
# sideslip that every estimator loses; 60 s autocrosses on the four surfaces at aggression 1.0-1.3 with rare
# frame loss, as the 24.
#
#   tools/eval/randomised_tuning.sh [build-dir] [out-dir]     -> out-dir/v<seed>.{log,truth.csv,meta.toml}
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
out=${2:-build/tunevary}
sim="$build/tools/sim/velest-sim"
mkdir -p "$out"
. tools/eval/tuning_plan.sh
for i in $(seq 0 16); do
  s=$((8101 + i))
  [ "$s" -eq 8114 ] && continue
  surface=$(tuning_surface "$i")
  aggression=$(tuning_aggression "$i")
  [ "$s" -eq 8117 ] && { surface=bumpy; aggression=1.25; }  # in 8114's place
  "$sim" drive --out "$out/v$s" --track autocross --track-seed "$s" --surface "$surface" --duration 60 \
    --aggression "$aggression" --seed "$s" --vary "$s" --fault frame_loss:all@0-end:0.0005 >/dev/null
done
echo "randomised_tuning.sh: 16 drives in $out"
