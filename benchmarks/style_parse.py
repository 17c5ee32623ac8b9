"""Time parsing + checking a 200-line style (target: <= 20 ms, median, warm parser).

    python benchmarks/style_parse.py [--repeat 50]
"""
from __future__ import annotations

import argparse
import time

from stylekit.dsl.load import load_style_text
from stylekit.dsl.parser import get_parser
from stylekit.manager import load_manager


def make_style(lines: int = 200) -> str:
    out = ['// generated benchmark style', 'style "bench"', 'description "200 lines"',
           'extends "ink"', 'param base = 1.5px range 0.1px to 10px', 'param k = 0.3',
           'pipeline {', '  contours: silhouette, crease(angle = 120deg), border',
           '  visibility: ray(spacing = 0.5px, refine = 6)', '  chaining: chain', '}']
    i = 0
    while len(out) < lines - 5:
        out += [f"layer l{i} {{",
                f"  select kind in {{silhouette, crease}} and length > {i % 7 + 1}px "
                f"and u < 0.{i % 9 + 1}",
                f"  stroke color mix(#102030, hsl({i * 7 % 360}deg, 0.5, 0.5), "
                "smoothstep(0, 1, u))",
                "    width clamp(base * taper(u, k) + sin(s / 10px) * 0.5px, 0.1px, 4px)",
                "    opacity if depth < 3wu then 1 else 0.5 cap round join round",
                "}"]
        i += 1
    out += ["regions {", "  bands 0.3, 0.7", "  fill lit #f5e6c8", "  fill shadow #5a4632", "}"]
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    a = ap.parse_args()
    registry = load_manager(autoload=False).registry
    text = make_style()
    t0 = time.perf_counter()
    get_parser()
    build = time.perf_counter() - t0
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        load_style_text(text, registry, "bench.style")
        times.append(time.perf_counter() - t0)
    times.sort()
    median = times[len(times) // 2] * 1e3
    print(f"{len(text.splitlines())}-line style: parse + check median {median:.1f} ms "
          f"(min {times[0] * 1e3:.1f}, max {times[-1] * 1e3:.1f}; {a.repeat} runs); "
          f"building the parser once per process: {build * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
