#!/usr/bin/env python3
"""analyze.py -- metrics and paper-style plots of a recorded dcm_walking run.

    analyze.py RUN_DIR_OR_BAG [--out DIR]

Reads the bag with rosbags (a bag cut short by a crash too: it says so and analyses what is
there), writes DIR/metrics.json (distance, speed, fall, RMS tracking errors of DCM / CoM / ZMP,
foot position errors per axis; deterministic: identical for two lockstep runs of the same
command), DIR/compute.json (per node and stage compute times, wall-clock dependent), and PNG
plots: dcm.png, com.png, zmp.png (desired vs measured, paper Fig. 4/5), left_foot.png (Fig. 6),
topdown.png (footsteps, DCM / CoM / ZMP paths, Fig. 3) and compute_hist.png.
DIR defaults to RUN_DIR/analysis (or BAG/../analysis).
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='analyze.py', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('path', help='run folder (holding bag/) or a bag folder / .mcap file')
    ap.add_argument('--out', default=None, help='output folder')
    ap.add_argument('--no-plots', action='store_true', help='metrics only')
    a = ap.parse_args(argv)
    path = os.path.abspath(a.path)
    bag = os.path.join(path, 'bag') if os.path.isdir(os.path.join(path, 'bag')) else path
    if not os.path.exists(bag):
        print('error: %s is not a run folder or a bag' % a.path, file=sys.stderr)
        return 2
    out = a.out or os.path.join(os.path.dirname(bag.rstrip('/')), 'analysis')
    from dcm_walking.analysis.metrics import compute_metrics, compute_times, load_run
    try:
        rd = load_run(bag)
    except Exception as e:  # noqa: BLE001
        print('error: cannot read %s: %s' % (bag, e), file=sys.stderr)
        return 1
    if rd.truncated:
        print('warning: %s is TRUNCATED (the run was cut short); analysing what is there' % bag,
              file=sys.stderr)
    m = compute_metrics(rd)
    m.pop('compute_ms', None)
    # best-effort topics (/clock) may drop samples in any reader: their counts are not
    # reproducible, so they stay out of the deterministic metrics (summary.json keeps them)
    from dcm_walking import contract
    m['message_counts'] = {t: n for t, n in (m.get('message_counts') or {}).items()
                           if contract.topic(t).qos.reliability == 'reliable'}
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, 'metrics.json'), 'w') as f:
        json.dump(m, f, indent=1, sort_keys=True)
    with open(os.path.join(out, 'compute.json'), 'w') as f:
        json.dump(compute_times(rd), f, indent=1, sort_keys=True)
    made = []
    if not a.no_plots:
        from dcm_walking.analysis.plots import make_all
        made = make_all(rd, out)
    print(json.dumps({k: m[k] for k in ('truncated', 'distance_m', 'mean_speed_mps', 'fell',
                                        'fall_time_s', 'rms_dcm_m', 'rms_com_m', 'rms_zmp_m')
                      if k in m}, indent=1))
    for p in made:
        print('wrote', p)
    print(out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
