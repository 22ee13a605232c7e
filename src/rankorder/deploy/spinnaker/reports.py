"""Summaries of sPyNNaker's mapping reports (placements, routing tables, per-core SDRAM) as data and Markdown."""

from __future__ import annotations

import re
from pathlib import Path

VERTEX = re.compile(r"^\*\*\*\* Vertex: '(.*)'")
SLICE = re.compile(r"^\s+Slice \((\d+):(\d+)\) on core \((\d+), (\d+), (\d+)\)")
SDRAM = re.compile(r"SDRAM reqs for core \((\d+),(\d+),(\d+)\) is .* \((\d+) bytes\) for Placement\(vertex=(.*?), x=")
ENTRIES = re.compile(r"Router contains (\d+) entries")


def _read(path: Path) -> str:
    return path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""


def summarise(report_dir: Path, network=None) -> dict:
    report_dir = Path(report_dir)
    vertices: dict[str, dict] = {}
    current = None
    for line in _read(report_dir / "placement_by_vertex_using_graph.rpt").splitlines():
        m = VERTEX.match(line)
        if m:
            current = vertices.setdefault(m.group(1), {"model": None, "size": None, "cores": []})
            continue
        if current is None:
            continue
        if line.startswith("Model:"):
            current["model"] = line.split(":", 1)[1].strip()
        elif line.startswith("Pop size:"):
            current["size"] = int(line.split(":", 1)[1])
        else:
            m = SLICE.match(line)
            if m:
                lo, hi, x, y, p = map(int, m.groups())
                current["cores"].append({"core": [x, y, p], "neurons": [lo, hi]})
    sdram: dict[str, int] = {}
    for m in SDRAM.finditer(_read(report_dir / "chip_sdram_usage_by_core.rpt")):
        x, y, p, b, vertex = m.groups()
        if not vertex.startswith("SYSTEM"):
            sdram[f"{x},{y},{p}"] = int(b)
    tables = {}
    for f in sorted((report_dir / "routing_tables_generated").glob("routing_table_*.rpt")):
        m = ENTRIES.search(_read(f))
        if m:
            tables[f.stem.replace("routing_table_", "").replace("_", ",")] = int(m.group(1))
    compressed = {}
    for f in sorted((report_dir / "compressed_routing_tables_generated").glob("routing_table_*.rpt")):
        m = ENTRIES.search(_read(f))
        if m:
            compressed[f.stem.replace("routing_table_", "").replace("_", ",")] = int(m.group(1))
    for v in vertices.values():
        v["sdram_bytes"] = sum(sdram.get(",".join(map(str, c["core"])), 0) for c in v["cores"])
    names = {p.name for p in network.populations} if network is not None else set()
    split = sorted(n for n, v in vertices.items() if n in names and len(v["cores"]) > 1)
    app_cores = sum(len(v["cores"]) for v in vertices.values())
    chips = sorted({tuple(c["core"][:2]) for v in vertices.values() for c in v["cores"]})
    return {"board": "virtual SpiNNaker 1 (version 5, 48 chips)", "vertices": vertices,
            "application_cores": app_cores, "chips_used": [list(c) for c in chips],
            "split_over_cores": split, "routing_entries_per_chip": tables,
            "compressed_routing_entries_per_chip": compressed,
            "routing_entries_total": sum(tables.values()), "sdram_bytes_total": sum(sdram.values()),
            "routing_summary": " ".join(l.strip() for l in _read(report_dir / "routing_summary.rpt").splitlines()
                                        if l.startswith("Total entries"))}


def markdown(summary: dict, estimate: dict) -> str:
    lines = [f"# SpiNNaker deployment of `{summary['network']}`", "",
             f"Bundle: `{summary['script']}` with `data/` (run it with sPyNNaker; `--map-only` maps without running).",
             ""]
    vb = summary.get("spinnaker1_virtual_board")
    if vb:
        lines += ["## SpiNNaker 1: sPyNNaker's mapping on a virtual board", "",
                  f"{vb['application_cores']} application cores on {len(vb['chips_used'])} chip(s); "
                  f"{vb['routing_entries_total']} routing entries; {vb['sdram_bytes_total']} bytes SDRAM planned.",
                  "", "| vertex | model | neurons | cores | SDRAM (bytes) |", "|---|---|---|---|---|"]
        for name, v in vb["vertices"].items():
            cores = ", ".join("(%d,%d,%d)" % tuple(c["core"]) for c in v["cores"])
            lines.append(f"| {name} | {v['model']} | {v['size']} | {cores} | {v['sdram_bytes']} |")
        lines += ["", "Routing entries per chip: " + ", ".join(f"({k}): {n}" for k, n in
                                                          vb["routing_entries_per_chip"].items()), ""]
        if vb["split_over_cores"]:
            lines += [f"Split over several cores (256 neurons per core): {', '.join(vb['split_over_cores'])}.", ""]
    worst: dict[str, dict] = {}
    for b in summary.get("alpha_bounds", []):
        w = worst.setdefault(b["population"], {**b, "need": 0.0})
        w["need"] = max(w["need"], abs(b["alpha_mV"]), abs(b["alpha_minus_v_mV"]))
    if worst:
        lines += ["## Numbers: sPyNNaker's alpha = I tau_m / cm (s16.15, |x| < 65536)", "",
                  "Bound per population (docs/deploy.md); a voltage scale s > 1 means cm x s, voltages / s.", "",
                  "| population | voltage scale s | alpha bound (mV) | V step / v_thresh |", "|---|---|---|---|"]
        for name, w in worst.items():
            step = f"{w['v_step_of_threshold']:.2g}" if w["v_step_of_threshold"] else "-"
            lines.append(f"| {name} | {w['v_scale']:g} | {w['need']:.1f} | {step} |")
        lines.append("")
    lines += ["## SpiNNaker 2: per-PE estimate", "",
              f"{estimate['total']['pes']} PEs ({estimate['total']['chips']} chip(s) of "
              f"{estimate['hardware']['pes_per_chip']} PEs, {estimate['hardware']['sram_per_pe_bytes'] // 1024} kB "
              "SRAM each); assumptions in docs/deploy.md.", "",
              "| population | neurons | synapses in | bytes | PEs | split |", "|---|---|---|---|---|---|"]
    for r in estimate["populations"]:
        lines.append(f"| {r['population']} | {r['neurons']} | {r['synapses_in']} | {r['bytes']} | {r['pes']} | "
                     f"{'yes' if r['split'] else 'no'} |")
    lines += ["", "SpiNNaker 2's software stack imports the NIR graph: `rankorder export --target nir`.", ""]
    return "\n".join(lines)
