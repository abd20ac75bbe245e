# shellcheck shell=bash
# The tuning drives' plan, sourced by tools/reproduce.sh (step 4b: 24 drives of the car file's car, seeds
# 8001-8024) and tools/eval/randomised_tuning.sh (16 randomised cars, seeds 8101-8117): drive i's surface and
# aggression, in blocks of 8 whose aggressions repeat while the surfaces move on by one each block.
tuning_surfaces=(flat gravel bumpy wet flat gravel bumpy flat)
tuning_aggressions=(1.0 1.05 1.1 1.15 1.2 1.25 1.3 1.1)
tuning_surface() { echo "${tuning_surfaces[$((($1 % 8 + $1 / 8) % 8))]}"; }
tuning_aggression() { echo "${tuning_aggressions[$(($1 % 8))]}"; }
