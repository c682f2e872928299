"""The generated controller's size and cost: lines of C, object size, time per step, natively.

Run: ``python benchmarks/bench_codegen.py`` (needs CasADi, the ``[fast]`` extra, and ``cc``).
For ARSTC, ARSC and ARC at 10 kHz with a 20-bit encoder, the observer, one
sample of delay and a voltage limit, in double and single precision: the
non-blank lines of ``tceas_controller.c``, the size of the object's code
(``size``'s text), and the time of one ``tceas_step`` measured by a small C
harness (1e6 calls on changing inputs, best of 5 runs; ``clock_gettime``),
beside the sample period. Then, from the step's operation counts, an
estimate of the cycles on a 100-200 MHz microcontroller with a
double-precision FPU (labelled as one: no such processor was measured).
"""

import subprocess
import sys
import tempfile
from pathlib import Path

from tceas_ctrl.codegen import build_shared, digital_step, write_library
from tceas_ctrl.codegen.command import codegen_loop
from tceas_ctrl.codegen.library import CFLAGS, SOURCE, _compiler
from tceas_ctrl.params import DigitalParams

HARDWARE = DigitalParams(rate=10000.0, encoder_bits=20, speed_estimator="observer",
                         delay_samples=1, voltage_limit=(600.0, 700.0))

HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "tceas_controller.h"

int main(void)
{
    tceas_params p; tceas_state s; tceas_inputs in = {0}; tceas_outputs out;
    struct timespec a, b;
    double best = 1e30, sink = 0.0;
    int run, k;
    tceas_params_default(&p);
    for (run = 0; run < 5; run++) {
        tceas_init(&s);
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (k = 0; k < 1000000; k++) {
            in.qh = (tceas_real) (0.1 + 1e-7 * (k % 1000));
            in.qa = (tceas_real) (0.6 - 1e-7 * (k % 777));
            in.xdh = (tceas_real) 0.1; in.xda = (tceas_real) 0.6;
            tceas_step(&s, &p, &in, &out);
            sink += out.uh;
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        {
            double ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / 1e6;
            if (ns < best) best = ns;
        }
    }
    printf("%.1f %g\n", best, sink);
    return 0;
}
"""

# rough cycle costs on a Cortex-M7-class core with a double FPU (an estimate, not a measurement)
CYCLES = {"arith": 2, "div": 30, "transcendental": 150, "other": 2}


def _kinds(step):
    import casadi as ca
    fn = step.function
    counts = {"arith": 0, "div": 0, "transcendental": 0, "other": 0}
    trans = {ca.OP_TANH, ca.OP_EXP, ca.OP_SIN, ca.OP_COS, ca.OP_SQRT, ca.OP_LOG, ca.OP_POW,
             ca.OP_CONSTPOW, ca.OP_ATAN2, ca.OP_ATAN}
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        if op in (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST):
            continue
        if op in trans:
            counts["transcendental"] += 1
        elif op in (ca.OP_DIV, ca.OP_INV):
            counts["div"] += 1
        elif op in (ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE):
            counts["arith"] += 1
        else:
            counts["other"] += 1
    return counts


def main():
    cc = _compiler()
    print(f"bench_codegen: {cc}, {' '.join(CFLAGS)}; 10 kHz: a step must fit in 100 us")
    for controller in ("ARSTC", "ARSC", "ARC"):
        step = digital_step(codegen_loop(controller, HARDWARE))
        kinds = _kinds(step)
        for precision in ("double", "single"):
            with tempfile.TemporaryDirectory() as work:
                work = Path(work)
                write_library(step, work, precision)
                build_shared(work)
                obj = work / "tceas_controller.o"
                subprocess.run([cc, *CFLAGS, "-c", str(work / SOURCE), "-o", str(obj)],
                               check=True)
                text = subprocess.run(["size", str(obj)], capture_output=True, text=True,
                                      check=True).stdout.splitlines()[1].split()[0]
                (work / "harness.c").write_text(HARNESS)
                exe = work / "harness"
                subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-I", str(work),
                                str(work / "harness.c"), str(work / SOURCE), "-o", str(exe),
                                "-lm"], check=True)
                ns = float(subprocess.run([str(exe)], capture_output=True, text=True,
                                          check=True).stdout.split()[0])
                lines = sum(1 for line in (work / SOURCE).read_text().splitlines()
                            if line.strip())
            print(f"  {controller:5s} {precision:6s}: {lines} lines of C, {text} bytes of "
                  f"code, {ns:.0f} ns per step on this machine ({100e3 / ns:.0f}x within "
                  "the 100 us period)")
        cycles = sum(CYCLES[k] * n for k, n in kinds.items())
        print(f"  {controller:5s} operations per step: {kinds}; estimate (not measured): about "
              f"{cycles} cycles, {cycles / 200:.0f} to {cycles / 100:.0f} us at 200 to 100 MHz")


if __name__ == "__main__":
    sys.exit(main())
