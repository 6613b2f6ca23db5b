#!/usr/bin/env bash
# Regenerates the README's figures: the box sweep (seconds) and the sphere study, then
# copies the images shown in the README here. The sphere study reads its reference, two
# full-scale DEM runs of cases/sphere_m6_full.toml (about 1.5 hours each on 2 cores),
# from out/: they are made first where they are not there yet; the sweep's own runs take
# about 17 minutes on 2 cores (`--resume` keeps those already made).
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release
dusty=target/release/dusty
"$dusty" sweep cases/sweep_box.toml --out out/sweep_box
[ -f out/sphere_m6_full/summary.json ] ||
  "$dusty" run cases/sphere_m6_full.toml --force
[ -f out/sphere_m6_full_s2/summary.json ] ||
  "$dusty" run cases/sphere_m6_full.toml --seed 2 --out out/sphere_m6_full_s2 --force
"$dusty" sweep cases/sweep_sphere.toml --resume   # -> out/sweep_sweep_sphere
mkdir -p docs/figures/box docs/figures/sphere
for f in error_vs_time_dissipated angles time_vs_factor; do
  cp "out/sweep_box/$f.png" docs/figures/box/
done
for f in error_vs_time_energy_flux error_vs_time_intensity error_vs_time_collisions_near \
         time_vs_factor surface_intensity surface_normal_velocity surface_energy_flux \
         collisions_near_away angles; do
  cp "out/sweep_sweep_sphere/$f.png" docs/figures/sphere/
done
