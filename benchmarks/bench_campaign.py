"""Campaign throughput on this machine, in runs per second.

Run: ``python benchmarks/bench_campaign.py [DRAWS]``. Runs the default spec
(10 s servo runs on drawn roads, three controllers) with DRAWS draws
(default 10) on all cores, then a digital campaign (10 kHz, design-rule
gains, 2 s), and prints runs per second and what 200 draws x 3 controllers
would take. Targets: 200 x 3 continuous 10 s road runs in at most 5 min on
2 cores (issue 10), at most 1.5 min (issue 19). Asserts nothing.
"""

import sys
import tempfile

from tceas_ctrl.campaign import load_spec, run_campaign


def throughput(spec):
    with tempfile.TemporaryDirectory() as out:
        result = run_campaign(spec, out, progress=False)
    runs = spec.draws * len(spec.controllers)
    return runs, result["wall"], runs / result["wall"]


def main():
    draws = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    runs, wall, rate = throughput(load_spec(None, draws=draws))
    full = 600 / rate
    print(f"continuous, default spec (10 s servo, road): {runs} runs in {wall:.1f} s = "
          f"{rate:.2f} runs/s; 200 draws x 3 would take {full / 60:.1f} min")
    for issue, limit in ((10, 300), (19, 90)):
        print(f"target of issue {issue}: 200 x 3 continuous road runs <= {limit / 60:g} min: "
              f"{full / 60:.1f} min, {'met' if full <= limit else 'NOT met'}")
    digital = load_spec(None, draws=max(2, draws // 5), T=2.0, implementation="digital")
    digital = type(digital).from_dict({**digital.to_dict(), "digital": {
        "rate": 10000.0, "encoder_bits": 20, "speed_estimator": "observer",
        "delay_samples": 1}, "gain_scale": "design"})
    runs, wall, rate = throughput(digital)
    print(f"digital (10 kHz, 20 bits, observer, delay 1, design-rule gains, 2 s): {runs} runs "
          f"in {wall:.1f} s = {rate:.3f} runs/s")


if __name__ == "__main__":
    main()
