#!/usr/bin/env bash
# Kernel x support x width x particle count on the balanced vortex, against a spectral
# reference: experiments/tradeoff/kernels.sh OUT. Writes OUT/kernels.csv.
# Every run takes its own plan's time step, shortened so that it ends exactly at
# T = 10/f0; so one reference (at t = 0 and T) serves them all.
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=${1:?usage: kernels.sh OUT}
mkdir -p "$out/kernels"
scen=$here/vortex.yaml
T=1.6666666666666667

# name: settings (spacings); the default first. The kernel axis is compared at one
# composition, Verlet, as it was before the defaults moved to order 8 and Blanes-Moan
# (orders.sh sweeps order x width x composition; "default" is sphswe's default)
V="--set time.scheme=verlet"
G="--set kernel.type=gaussian $V"
P="--set kernel.type=periodic_gaussian --set kernel.order=2 $V"
settings=(
  "default|"
  "gauss-w1.5-s6|$G"
  "gauss-w1.5-s6-lattice|$G --set particles.masses=lattice"
  "gauss-w1.5-s4.5|$G --set kernel.support=4.5 --set kernel.width=1.5"
  "gauss-w1.25-s5|$G --set kernel.support=5 --set kernel.width=1.25"
  "gauss-w1.75-s7|$G --set kernel.support=7 --set kernel.width=1.75"
  "gauss-w2-s8|$G --set kernel.support=8 --set kernel.width=2"
  "gauss-w1-s4|$G --set kernel.support=4 --set kernel.width=1"
  "c4-s5|$V --set kernel.type=wendland_c4 --set kernel.support=5"
  "c4-s6|$V --set kernel.type=wendland_c4 --set kernel.support=6"
  "c2-s2.5|$V --set kernel.type=wendland_c2 --set kernel.support=2.5"
  "imq-s5|$V --set kernel.type=imq --set kernel.support=5"
  # summed spectrally (no cut): the periodic Gaussian of order 2 at width 1.5 and three
  # tolerances, two other widths, and the paper's periodic IMQ (with its default masses,
  # interpolated, and with lattice masses, whose depth its transform scales)
  "spec-gauss-w1.5-t1e-8|$P"
  "spec-gauss-w1.5-t1e-6|$P --set kernel.tolerance=1e-6"
  "spec-gauss-w1.5-t1e-4|$P --set kernel.tolerance=1e-4"
  "spec-gauss-w1.25-t1e-6|$P --set kernel.support=5 --set kernel.tolerance=1e-6"
  "spec-gauss-w2-t1e-6|$P --set kernel.support=8 --set kernel.tolerance=1e-6"
  "spec-imq|$V --set kernel.type=periodic_imq --set kernel.tolerance=1e-6"
  "spec-imq-lattice|$V --set kernel.type=periodic_imq --set particles.masses=lattice --set kernel.tolerance=1e-6"
)
for n in ${COUNTS:-4096 16384 65536}; do
  for s in "${settings[@]}"; do
    name=${s%%|*}
    read -r -a extra <<< "${s#*|}"
    # the wide settings at 65536 particles cost minutes each: the default, the former default,
    # two others and
    # the spectral Gaussian at two tolerances
    if [ "$n" -gt 20000 ] && [[ ! "$name" =~ ^(default|gauss-w1.5-s6|gauss-w1.5-s4.5|c4-s5|spec-gauss-w1.5-t1e-(6|4))$ ]]; then
      continue
    fi
    echo "kernels: N=$n $name" >&2
    run_to "n$n-$name" "$scen" "$T" "$out/kernels" --set particles.count="$n" "${extra[@]}"
  done
done
# the spectral reference at t = 0 and T (128 x 128: the default reaches 3e-7 at 65,536)
first=$(ls -d "$out"/kernels/*/ | head -n 1)
"$PY" "$here/spectral.py" "$first" -o "$out/vortex-reference.nc" --n 128 >/dev/null
"$SPHSWE" analyze "$out"/kernels/* --reference "$out/vortex-reference.nc" --format csv \
  > "$out/kernels.csv"
echo "$out/kernels.csv"
