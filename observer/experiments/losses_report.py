"""Tables and a picture of where the corridor's robots are lost (observer.experiments.losses)."""

from __future__ import annotations

from pathlib import Path

from observer.experiments.losses import CLASSES

COLOURS = ("#2a9d8f", "#e9c46a", "#e76f51", "#6d597a", "#8d99ae")


def loss_rows(rows: list[dict]) -> list[list[str]]:
    """``[curve, robots left behind per run, one cell per class]`` for the curves that
    carry loss classes (the batch engine's); cells: mean per run (share of the lost)."""
    out = []
    for r in rows:
        L = r.get("losses")
        if not L:
            continue
        total = L["total_per_run"]
        cells = [f"{v:.1f} ({100 * v / total:.0f}%)" if total > 0 else "0.0"
                 for v in [*L["per_run"], L.get("alone_per_run", float("nan"))]]
        out.append([r["label"], f"{total:.1f}", *cells])
    return out


def loss_markdown(rows: list[dict]) -> list[str]:
    body = loss_rows(rows)
    if not body:
        return []
    runs = rows[0]["runs"]
    out = [f"Robots left behind, by where they were at the stage's close (mean per run over "
           f"all five stages, {runs} runs; share of the lost in brackets; classes: "
           "docs/results.md, 'Where robots are lost').", "",
           "| curve | left behind | " + " | ".join(CLASSES) + " | of all lost: alone |",
           "|---|---|" + "---|" * (len(CLASSES) + 1)]
    out += ["| " + " | ".join(cells) + " |" for cells in body]
    out.append("")
    return out


def loss_text(figure: str, rows: list[dict]) -> str:
    """The same table as aligned plain text, for the terminal."""
    body = loss_rows(rows)
    if not body:
        return ""
    head = ["curve", "left behind", *CLASSES, "alone"]
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    line = "  ".join
    out = [f"figure {figure}: robots left behind per run, by class"]
    out.append(line(h.ljust(w) for h, w in zip(head, widths)))
    out += [line(c.ljust(w) for c, w in zip(cells, widths)) for cells in body]
    return "\n".join(out)


def plot_losses(figure: str, rows: list[dict], out_dir: Path, width: float,
                height: float) -> Path | None:
    """Where the lost robots stood (the first runs' positions, every stage drawn on one
    ``width x height`` stage), one panel per curve, coloured by class."""
    panels = [r for r in rows if r.get("loss_points")]
    if not panels:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(2, len(panels))
    nrows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(6.2 * cols, 3.9 * nrows), dpi=110,
                             squeeze=False)
    for ax, r in zip(axes.flat, panels):
        pts = r["loss_points"]
        runs = len({p[0] for p in pts})
        for k, name in enumerate(CLASSES):
            xs = [p[2] for p in pts if p[4] == k]
            ys = [p[3] for p in pts if p[4] == k]
            if xs:
                ax.scatter(xs, ys, s=6, color=COLOURS[k], label=f"{name} ({len(xs)})")
        ax.set_xlim(0, width)
        ax.set_ylim(0, height)
        ax.set_aspect("equal")
        ax.set_title(f"{r['label']}: lost robots of {runs} run(s)", fontsize=9)
        ax.legend(fontsize=6, loc="upper left", markerscale=2)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    fig.suptitle(f"Fig {figure}: where robots are left behind (x within each stage)",
                 fontsize=10)
    fig.tight_layout()
    path = Path(out_dir) / f"losses-{figure}.png"
    fig.savefig(path)
    plt.close(fig)
    return path
