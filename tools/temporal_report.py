"""The temporal benchmark's outputs: metrics.csv, summary.csv, summary.md, error_per_frame.png,
frames.png, and
the temporal target: mean relMSE of rf_temporal <= 1/4 of rf_reset's and <= atrous_temporal's, at
<= 1.2x rf_reset's GPU ms per frame."""
import csv
import math
import os
import shlex
import sys

LABELS = {
    "rf_reset": "RF, reset on move",
    "rf_temporal": "RF, temporal reuse",
    "rf_temporal_records4": "RF, temporal reuse, 4 record frames",
    "rf_temporal_history1": "RF, 4 record frames, no accumulator history",
    "rf_temporal_history8": "RF, temporal reuse, history <= 8",
    "rf_temporal_history16": "RF, temporal reuse, history <= 16",
    "pt_temporal": "PT, temporal reuse",
    "atrous_temporal": "à-trous, temporal (SVGF-style)",
    "atrous_reset": "à-trous, reset on move",
    "pt_reset": "PT, reset on move",
    "oidn_reset": "OIDN on PT reset-on-move frames",
}


# One colour per method, solid with temporal reuse, dashed when accumulation resets on every move.
STYLES = {
    "rf_reset": ("tab:blue", "--"), "rf_temporal": ("tab:blue", "-"),
    "atrous_reset": ("tab:red", "--"), "atrous_temporal": ("tab:red", "-"),
    "pt_reset": ("tab:purple", "--"), "pt_temporal": ("tab:purple", "-"), "oidn_reset": ("tab:brown", "--"),
    "rf_temporal_records4": ("tab:cyan", "-"), "rf_temporal_history1": ("tab:green", "-"),
    "rf_temporal_history8": ("tab:olive", "-"), "rf_temporal_history16": ("tab:gray", "-"),
}


def num(v, fmt):
    return "–" if math.isnan(v) else format(v, fmt)


def gpu_ms(summary):
    """Render passes only: the display pass and blit are the same for every config."""
    return sum(v for k, v in summary["passes"].items() if k != "display")


def mean(values):
    vals = [v for v in values if not math.isnan(v)]
    return sum(vals) / len(vals) if vals else float("nan")


def config_stats(results):
    stats = {}
    for name, r in results.items():
        s = r["summary"]
        if name == "oidn_reset":
            gpu, passes = gpu_ms(results["pt_reset"]["summary"]), "pt_reset's + OIDN on the CPU"
        else:
            gpu, passes = gpu_ms(s), ", ".join(f"{k} {v:.2f}" for k, v in s["passes"].items())
        stats[name] = {"relmse": mean([row["relmse"] for row in r["rows"]]),
                       "flip": mean([row["flip"] for row in r["rows"]]),
                       "gpu_ms": gpu, "passes": passes, "wall_ms": s.get("wall_ms", float("nan")),
                       "oidn_cpu_ms": s.get("oidn_cpu_ms", float("nan")),
                       "nonfinite": sum(row["nonfinite"] for row in r["rows"])}
    return stats


def verdict(stats):
    need = ("rf_reset", "rf_temporal", "atrous_temporal")
    if any(n not in stats for n in need):
        return "temporal target: not checked (needs configs rf_reset, rf_temporal, atrous_temporal)"
    t, r, a = stats["rf_temporal"], stats["rf_reset"], stats["atrous_temporal"]
    checks = [
        (f"relMSE rf_temporal {t['relmse']:.4g} <= 1/4 of rf_reset {r['relmse']:.4g} ({r['relmse'] / 4:.4g})",
         t["relmse"] <= r["relmse"] / 4),
        (f"relMSE rf_temporal {t['relmse']:.4g} <= atrous_temporal {a['relmse']:.4g}", t["relmse"] <= a["relmse"]),
        (f"GPU ms/frame rf_temporal {t['gpu_ms']:.2f} <= 1.2x rf_reset {r['gpu_ms']:.2f} ({1.2 * r['gpu_ms']:.2f})",
         t["gpu_ms"] <= 1.2 * r["gpu_ms"]),
    ]
    lines = [f"  {'MET    ' if ok else 'NOT MET'} {text}" for text, ok in checks]
    head = "temporal target: " + ("MET" if all(ok for _, ok in checks) else "NOT MET")
    return "\n".join([head] + lines)


def write_metrics_csv(path, results, floor):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["config", "frame", "relmse", "flip", "nonfinite", "ref_relmse_floor"])
        for name, r in results.items():
            for row in r["rows"]:
                w.writerow([name, row["frame"], f"{row['relmse']:.6g}", f"{row['flip']:.6g}", row["nonfinite"],
                            f"{floor[row['frame']]:.4g}"])


def write_summary_csv(path, stats):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["config", "mean_relmse", "mean_flip", "gpu_ms_per_frame", "wall_ms_per_frame",
                    "oidn_cpu_ms_per_frame", "nonfinite", "passes_gpu_ms"])
        for name, s in stats.items():
            w.writerow([name, f"{s['relmse']:.6g}", f"{s['flip']:.6g}", f"{s['gpu_ms']:.3f}", f"{s['wall_ms']:.2f}",
                        "" if math.isnan(s["oidn_cpu_ms"]) else f"{s['oidn_cpu_ms']:.1f}", s["nonfinite"], s["passes"]])


def plot(path, results, floor, title):
    import matplotlib.pyplot as plt  # after rfpt_compare.import_modules() chose the Agg backend
    fig, (ax_r, ax_f) = plt.subplots(1, 2, figsize=(13, 4.8))
    for name, r in results.items():
        frames = [row["frame"] for row in r["rows"]]
        color, style = STYLES.get(name, (None, "-"))
        for ax, metric in ((ax_r, "relmse"), (ax_f, "flip")):
            ax.plot(frames, [row[metric] for row in r["rows"]], style, color=color, label=LABELS.get(name, name), lw=1.4)
    if not all(math.isnan(v) for v in floor):
        ax_r.plot(range(len(floor)), floor, "k:", lw=1, label="reference's own noise (relMSE floor)")
    ax_r.set_yscale("log")
    ax_r.set_ylabel("relMSE (eps 0.01), log")
    ax_f.set_ylabel("FLIP (HDR)")
    for ax in (ax_r, ax_f):
        ax.set_xlabel("frame")
        ax.grid(True, which="both", alpha=0.3)
    ax_r.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def filmstrip(args, path, results, refs, columns=6):
    """Reference and every config at evenly spaced frames (the last one included), tone-mapped as
    rfpt's PNGs: to check the path and to see what the numbers mean."""
    import matplotlib.pyplot as plt
    import rfpt_compare as rc
    np, n = args.mods["numpy"], len(refs)
    picks = sorted({round(i * (n - 1) / max(columns - 1, 1)) for i in range(min(columns, n))})
    rows = [("reference", refs)] + [(name, r["frames"]) for name, r in results.items()]
    fig, axes = plt.subplots(len(rows), len(picks), figsize=(1.6 * len(picks), 1.7 * len(rows)), squeeze=False)
    for i, (name, frames) in enumerate(rows):
        for j, k in enumerate(picks):
            ax = axes[i][j]
            ch = rc.read_exr(args.mods, frames[k], name)
            ax.imshow(rc.tonemap(np, rc.rgb_of(args.mods, ch, "", frames[k]), 1.0), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(f"frame {k}", fontsize=8)
            if j == 0:
                ax.set_ylabel(name, fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=80)  # noise compresses badly: keep the committed PNGs small
    plt.close(fig)


def command_line():
    return "python3 " + " ".join(shlex.quote(a) for a in sys.argv)


def write_markdown(path, args, stats, results, floor, ref_cache, seconds, text):
    lines = [f"# Temporal benchmark: {args.scene}, {os.path.basename(args.path)}, {args.size}, {args.frames} frames", "",
             "```sh", command_line(), "```", "",
             f"References: PT {args.reference_spp} spp, seed {args.reference_seed}, via rfpt {args.reference_via} "
             f"(cache {ref_cache}); mean reference relMSE floor {mean(floor):.3g}. Configs' seed {args.seed}. "
             f"Whole run {seconds:.0f} s.", "",
             "| config | mean relMSE | mean FLIP | GPU ms/frame | wall ms/frame | GPU ms per pass |",
             "|---|---:|---:|---:|---:|---|"]
    for name, s in stats.items():
        extra = f" (+ OIDN {s['oidn_cpu_ms']:.0f} ms CPU)" if not math.isnan(s["oidn_cpu_ms"]) else ""
        lines.append(f"| {LABELS.get(name, name)} (`{name}`) | {s['relmse']:.4g} | {s['flip']:.4f} | "
                     f"{s['gpu_ms']:.2f}{extra} | {num(s['wall_ms'], '.1f')} | {s['passes']} |")
    lines += ["", "GPU ms per frame: the view summary's mean GPU ms of every pass but display, summed.", "",
              "```", text, "```", "", "View summary lines:", ""]
    for name, r in results.items():
        s = r["summary"]
        lines.append(f"- `{name}`: " + (f"`{s['line']}`" if "line" in s else s.get("note", "")))
    if any(s["nonfinite"] for s in stats.values()):
        lines += ["", "Non-finite values were skipped by rfpt diff: "
                  + ", ".join(f"{n} {s['nonfinite']}" for n, s in stats.items() if s["nonfinite"])]
    lines += ["", "![error per frame](error_per_frame.png)", "", "![frames](frames.png)", ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))


def write_all(args, results, refs, floor, ref_cache, seconds):
    stats = config_stats(results)
    text = verdict(stats)
    write_metrics_csv(os.path.join(args.out, "metrics.csv"), results, floor)
    write_summary_csv(os.path.join(args.out, "summary.csv"), stats)
    title = f"{args.scene}, {os.path.basename(args.path)}, {args.size}, reference PT {args.reference_spp} spp"
    plot(os.path.join(args.out, "error_per_frame.png"), results, floor, title)
    filmstrip(args, os.path.join(args.out, "frames.png"), results, refs)
    write_markdown(os.path.join(args.out, "summary.md"), args, stats, results, floor, ref_cache, seconds, text)
    table = "\n".join(f"  {n:16s} relMSE {s['relmse']:.4g}  FLIP {s['flip']:.4f}  GPU {s['gpu_ms']:.2f} ms/frame"
                      for n, s in stats.items())
    return f"{table}\n{text}\nwritten: {os.path.join(args.out, 'summary.md')}"
