#!/usr/bin/python3
"""SPEC §8: the figures of the accuracy study (seed Fig 10.4, 10.7, 10.8, 10.9, 10.14, 10.15).

Usage: /usr/bin/python3 experiments/plot.py DIR   (DIR holds results.json from
`cedar experiment accuracy`; the figures go to DIR/figures/). Debian's matplotlib loads only
under /usr/bin/python3.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"BIR": dict(color="black", marker="s"), "OpenVDB": dict(color="tab:orange", marker="D")}
CDR_COLOURS = ["tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
               "tab:gray", "tab:olive", "tab:cyan"]


def series(rows, table_bits_only, table_bits):
    """{label: rows sorted by res}: the BIR, every CDR b (or only the table's b), OpenVDB."""
    out = {}
    for r in rows:
        if r["method"] == "CDR" and table_bits_only and r["bits"] not in table_bits:
            continue
        out.setdefault(r["label"], []).append(r)
    for v in out.values():
        v.sort(key=lambda r: r["res"])
    order = lambda k: (0 if k == "BIR" else 2 if k == "OpenVDB" else 1,
                       int(k.split("=")[1]) if "=" in k else 0)
    return dict(sorted(out.items(), key=lambda kv: order(kv[0])))


def style(label, k):
    if label in STYLE:
        return STYLE[label]
    return dict(color=CDR_COLOURS[k % len(CDR_COLOURS)], marker="o")


def positive(xs, ys):
    pairs = [(x, y) for x, y in zip(xs, ys) if x > 0 and y > 0]
    return [p[0] for p in pairs], [p[1] for p in pairs]


def plot(ax, groups, x, y, **kw):
    for k, (label, rs) in enumerate(groups.items()):
        xs, ys = positive([x(r) for r in rs], [y(r) for r in rs])
        if xs:
            ax.plot(xs, ys, label=label, linewidth=1.2, markersize=4, **style(label, k), **kw)


def finish(fig, ax, path, title, xlabel, ylabel):
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def main(argv):
    if len(argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    directory = argv[1]
    try:
        with open(os.path.join(directory, "results.json")) as f:
            results = json.load(f)
    except (OSError, ValueError) as e:
        sys.stderr.write(f"plot.py: {directory}/results.json: {e}\n")
        return 1
    rows = results["rows"]
    table_bits = results["parameters"]["table_bits"]
    figures = os.path.join(directory, "figures")
    os.makedirs(figures, exist_ok=True)
    res_label = "resolution 1/σ (mm⁻¹)"
    few = series(rows, True, table_bits)
    every = series(rows, False, table_bits)

    # Fig 10.4: vertex and triangle counts.
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    plot(axes[0], few, lambda r: r["res"], lambda r: r["nv"])
    finish_counts = [("NV: vertices", axes[0]), ("NT: triangles", axes[1])]
    plot(axes[1], few, lambda r: r["res"], lambda r: r["nt"])
    for title, ax in finish_counts:
        ax.set_xscale("log"), ax.set_yscale("log"), ax.set_title(title, fontsize=10)
        ax.set_xlabel(res_label), ax.grid(True, which="both", alpha=0.3), ax.legend(fontsize=8)
    fig.suptitle("Fig 10.4 — mesh size of the test ball (r = 5 mm)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(figures, "fig10_4_counts.png"), dpi=110, metadata={"Software": None})
    plt.close(fig)

    # Fig 10.7: the largest vertex errors inside (maxn) and outside (maxp).
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    plot(axes[0], few, lambda r: r["res"], lambda r: r["maxn"])
    plot(axes[1], few, lambda r: r["res"], lambda r: r["maxp"])
    for title, ax in [("maxn: largest |e| inside (mm)", axes[0]),
                      ("maxp: largest e outside (mm)", axes[1])]:
        ax.set_xscale("log"), ax.set_yscale("log"), ax.set_title(title, fontsize=10)
        ax.set_xlabel(res_label), ax.grid(True, which="both", alpha=0.3), ax.legend(fontsize=8)
    fig.suptitle("Fig 10.7 — maximal vertex error", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(figures, "fig10_7_vertex_error_max.png"), dpi=110,
                metadata={"Software": None})
    plt.close(fig)

    # Fig 10.8: RMS vertex error against resolution, every b.
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    plot(ax, every, lambda r: r["res"], lambda r: r["rmse"])
    finish(fig, ax, os.path.join(figures, "fig10_8_rmse.png"),
           "Fig 10.8 — area-weighted RMS vertex error", res_label, "rmse (mm)")

    # Fig 10.9: RMS vertex error against storage (a), bits of the non-trivial cells.
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    plot(ax, every, lambda r: r["storage_a_bits"], lambda r: r["rmse"])
    finish(fig, ax, os.path.join(figures, "fig10_9_rmse_vs_storage.png"),
           "Fig 10.9 — rmse against storage (a)", "bits of the non-trivial cells", "rmse (mm)")

    # Fig 10.14: RMS normal error against resolution.
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    plot(ax, every, lambda r: r["res"], lambda r: r["rmsn"])
    finish(fig, ax, os.path.join(figures, "fig10_14_rmsn.png"),
           "Fig 10.14 — area-weighted RMS normal error", res_label, "rmsn (degrees)")

    # Fig 10.15: RMS normal error against storage (b), bits of the stored file.
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    plot(ax, every, lambda r: r["storage_b_bits"], lambda r: r["rmsn"])
    finish(fig, ax, os.path.join(figures, "fig10_15_rmsn_vs_storage.png"),
           "Fig 10.15 — rmsn against storage (b)", "bits of the file (.cedar; OpenVDB .vdb half)",
           "rmsn (degrees)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
