#!/usr/bin/env bash
# A(15 mm) of configuration 3 (R = 25 mm) on the shear layer with the literal anchor, over
# numerical settings (README, "Doubts", the anisotropy fact). Usage, from the repository:
#   cargo build --release && bash docs/anisotropy_scatter.sh [friction]         # about 5 min
# prints label, anisotropy, F(10 mm), steps and status for each of 38 [solver] changes;
#   cargo build --release && bash docs/anisotropy_scatter.sh [friction] depth   # about 6 min
# runs them on to 15.6 mm (a sample every 0.015 mm) and prints A(d) from 14.85 mm and the
# slips of scale 4 (the turning scale, whose tip rests on scale 5) on the indenter.
set -euo pipefail
friction=${1:-0.2}
case ${2:-scatter} in
    scatter) depth=15.0 samples="" report=report ;;
    depth) depth=15.6 samples="samples = 1040\n" report=report_depth ;;
    *) echo "anisotropy_scatter.sh: mode '$2' is neither 'scatter' nor 'depth'" >&2; exit 2 ;;
esac
bin=$PWD/target/release/squama
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
run() {
    local label=$1 solver=$2 f=$work/$1.toml
    sed "s/^name = .*/name = \"$label\"/; s/^angle_deg = .*/&\nfriction = $friction/;
         s/^depth_mm = .*/depth_mm = $depth/" scenes/config-3.toml > "$f"
    printf '\n[model]\nfoundation = "shear_layer"\nanchor = "literal"\n\n[solver]\n%b%b\n' \
        "$samples" "$solver" >> "$f"
    "$bin" run "$f" --out "$work/$label" > /dev/null 2>&1 || true
    "$report" "$label"
}
report() {
    python3 -c "import json,sys; s=json.load(open(sys.argv[1]));
print('%-10s %.4f %7.2f %7d %s' % (sys.argv[2], s['anisotropy'], s['force_at_10mm_n'] or 0,
      s['steps'], s['status']))" "$work/$1/summary.json" "$1"
}
report_depth() {
    python3 - "$work/$1" "$1" <<'PY'
import csv, sys
out, label = sys.argv[1], sys.argv[2]
at = {round(float(r["d_mm"]), 2): float(r["anisotropy"])
      for r in csv.DictReader(open(out + "/curve.csv"))}
slips = [float(e["d_mm"]) for e in csv.DictReader(open(out + "/events.csv"))
         if e["kind"] == "slide" and e["scale"] == "4" and e["with"] == "indenter"
         and float(e["d_mm"]) > 14.3]
print("%-8s %s | slips of 4 after 14.3 mm: %s" % (label,
      " ".join("%.2f:%.4f" % (d, at.get(d, float("nan")))
               for d in (14.85, 15.0, 15.15, 15.3, 15.45, 15.6)),
      " ".join("%.3f" % d for d in slips)))
PY
}
run default ""
run pgs128 "pgs_iterations = 128"
run pgs256 "pgs_iterations = 256"
run iter2 "solver_iterations = 2"
run hz6e4 "contact_hz = 6.0e4"
run safety25 "dt_safety = 0.25"
run dt5e-5 "dt_max_s = 5e-5"
run dt2.5e-5 "dt_max_s = 2.5e-5"
run nogov "governor = false"
run damp0.15 "damping_ratio = 0.15"
run snap1 "snap_damping_ratio = 1.0"
for v in 2.5 5.0 9.0 9.5 10.5 11.0; do run "v$v" "drive_speed_mm_s = $v"; done
for s in 0.12 0.125 0.13 0.23 0.24 0.25 0.26 0.27 0.45 0.48 0.52 0.55; do
    run "h$s" "node_spacing_mm = $s"
done
run h.25dt "dt_max_s = 2.5e-5\nnode_spacing_mm = 0.25"
run v5dt "dt_max_s = 2.5e-5\ndrive_speed_mm_s = 5.0"
for s in 0.125 0.24 0.25 0.26; do
    run "h${s}v5dt" "dt_max_s = 2.5e-5\ndrive_speed_mm_s = 5.0\nnode_spacing_mm = $s"
done
run ref "dt_max_s = 2.5e-5\ndrive_speed_mm_s = 5.0\nnode_spacing_mm = 0.25\npgs_iterations = 128"
run ref_dt8 "dt_max_s = 1.25e-5\ndrive_speed_mm_s = 5.0\nnode_spacing_mm = 0.25\npgs_iterations = 128"
run finest "dt_max_s = 1.25e-5\ndrive_speed_mm_s = 2.5\nnode_spacing_mm = 0.25"
