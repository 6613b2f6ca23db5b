#!/usr/bin/env bash
# Regenerates the README's figures: the box sweep (seconds) and the sphere study (about
# 20 minutes on 2 cores), then copies the images shown in the README here.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo run --release -- sweep cases/sweep_box.toml --out out/sweep_box
cargo run --release -- sweep cases/sweep_sphere.toml --out out/sweep_sphere
mkdir -p docs/figures/box docs/figures/sphere
for f in error_vs_time_dissipated angles time_vs_factor; do
  cp "out/sweep_box/$f.png" docs/figures/box/
done
for f in error_vs_time_energy_flux error_vs_time_intensity time_vs_factor surface_intensity \
         surface_normal_velocity surface_energy_flux collisions_near_away angles; do
  cp "out/sweep_sphere/$f.png" docs/figures/sphere/
done
