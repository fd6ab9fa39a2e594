#!/usr/bin/env bash
# The control-law comparison table of docs/control.md and the README: every law of
# [controller] law on the paper scenario (20 s, metrics after 1 s) in four groups of cases,
# each run by `stewart-sim sweep`:
#   nominal       the plant is the controller's model
#   ±50 %         the plant's mass and inertia ×0.5 and ×1.5
#   payload       + a 100 kg payload whose centre of mass is 0.1 m off Po (x of P)
#   all effects   the payload + 50 Hz actuators, leg friction (50 N Coulomb, 200 N·s/m),
#                 1 µm encoders with 0.3 µm and 0.1 mm/s noise, a one-period delay
# Prints a markdown table (errors in µm and µrad). Not a test.
# Usage: bash deploy/control-table.sh [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
sim="$build/services/stewart-sim/stewart-sim"
out="${1:-$(mktemp -d /tmp/stewart-control-table.XXXXXX)}"
mkdir -p "$out"
laws=paper,integral,super_twisting,adaptive,computed_torque
payload=(--grid payload_mass=100 --grid payload_com_x=0.1)
effects=(--grid actuator_bandwidth=50 --grid friction_coulomb=50 --grid friction_viscous=200
         --grid encoder_resolution=1e-6 --grid encoder_noise=3e-7 --grid encoder_rate_noise=1e-4
         --grid delay_periods=1)
run() {  # NAME ARGS...
  local name=$1
  shift
  "$sim" sweep --quiet --law "$laws" --duration 20 --metrics-start 1 --jsonl "$out/$name.jsonl" "$@"
}
run nominal
run mass --grid mass_inertia_scale=0.5,1.5
run payload "${payload[@]}"
run effects "${payload[@]}" "${effects[@]}"
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
groups = [("nominal", "nominal"), ("mass", "±50 % mass, inertia"), ("payload", "+ payload"),
          ("effects", "+ payload, all effects")]
def six(v, scale=1e6):
    return " ".join(f"{x * scale:.3g}" for x in v[:3]) + " / " + " ".join(f"{x * scale:.3g}" for x in v[3:])
print("| case | law | RMS error x y z (µm) / roll pitch yaw (µrad) | max error (same) | peak force (N) | force variation (N/s) | saturated steps |")
print("|---|---|---|---|---|---|---|")
for file, label in groups:
    for line in open(f"{out}/{file}.jsonl"):
        row = json.loads(line)
        s = row["summary"]
        case = label
        if "mass_inertia_scale" in row["values"]:
            case += f" (×{row['values']['mass_inertia_scale']:g})"
        if not s["ok"]:
            print(f"| {case} | {row['law']} | failed: {s['failure']} | | | | |")
            continue
        print(f"| {case} | {row['law']} | {six(s['rms_error'])} | {six(s['max_error'])} | "
              f"{s['peak_leg_force']:.0f} | {s['force_total_variation_per_s']:.0f} | {s['saturated_steps']} |")
PY
echo "outputs: $out" >&2
