"""``maglev sweep SPEC.toml --out DIR``: many closed loops of one study on dask.distributed."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from maglev.cli.outputs import RUN_FAILED, output_folder

console = Console()
LOG_EVERY_S = 5.0
"""Without a terminal, one progress line this often [s of wall time]."""


def _fmt_s(seconds: float) -> str:
    if seconds != seconds:  # NaN: no rate yet
        return "?"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}:{s:02d}" if m else f"{s} s"


def sweep(
    spec_file: Path = typer.Argument(..., metavar="SPEC.toml", help="sweep spec (TOML)"),
    out: Path = typer.Option(..., help="output folder: points.parquet, solver.log, runs/"),
    scheduler: str | None = typer.Option(None, help="address of a running dask scheduler "
                                                    "(default: a LocalCluster on this machine)"),
    workers: int = typer.Option(2, min=1, help="LocalCluster worker processes"),
    retry_failed: bool = typer.Option(False, help="run points whose row says 'failed' or "
                                                  "'incomplete' again (crashed ones always are)"),
) -> None:
    """Run every point of SPEC.toml with each of its controllers; one row per point and controller
    in DIR/points.parquet, written as rows arrive, and DIR/report.html (Pareto fronts of comfort
    against gap error). A rerun with the same --out skips finished points. Exit status 1 when a
    point failed, stopped early or crashed (its row says why)."""
    from maglev.studies.sweep import load_spec, read_table, run_sweep
    from maglev.studies.sweep.engine import TABLE

    spec = load_spec(spec_file)
    output_folder(out)
    n_tasks = len(spec.points) * len(spec.controllers)
    where = scheduler or f"LocalCluster, {workers} worker{'s' if workers > 1 else ''}"
    console.print(f"sweep {spec_file}: {len(spec.points)} points x {len(spec.controllers)} "
                  f"controllers ({', '.join(spec.controllers)}) of {spec.study.name} on {where}",
                  highlight=False, soft_wrap=True)
    last = [0.0]

    def progress(p) -> None:  # noqa: ANN001 - SweepProgress
        r = p.row or {}
        tail = f"  {r.get('reason', '')}"[:160] if r.get("status") != "ok" else ""
        line = (f"[{p.done + p.skipped}/{p.total + p.skipped}] {r.get('controller')} "
                f"{r.get('point_id')} {r.get('status')} ({r.get('wall_s', float('nan')):.1f} s)"
                f"  elapsed {_fmt_s(p.elapsed_s)}, ETA {_fmt_s(p.eta_s)}{tail}")
        if console.is_terminal or p.done == p.total or p.elapsed_s - last[0] >= LOG_EVERY_S \
                or r.get("status") != "ok":
            last[0] = p.elapsed_s
            console.print(line, highlight=False, markup=False, soft_wrap=True)

    retry = ("crashed", "failed", "incomplete") if retry_failed else ("crashed",)
    try:
        result = run_sweep(spec, out, workers=workers, scheduler=scheduler, retry=retry,
                           progress=progress)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: run_sweep has written the rows that came in
        table = read_table(out / TABLE)
        Console(stderr=True).print(
            f"[yellow]stopped: {len(table)} rows in {out / TABLE}; a rerun with the same --out runs "
            f"only the points still missing (exit status {RUN_FAILED})[/yellow]",
            highlight=False, soft_wrap=True)
        raise typer.Exit(RUN_FAILED) from None
    counts = ", ".join(f"{k} {v}" for k, v in result.counts.items() if v)
    console.print(f"ran {result.ran}, skipped {result.skipped} already in the table "
                  f"(of {n_tasks}){'; ' + counts if counts else ''}; wall {result.wall_s:.1f} s",
                  highlight=False, soft_wrap=True)
    console.print(f"[green]table:[/green] {result.path}", highlight=False, soft_wrap=True)
    from maglev.analysis.sweep_report import write_sweep_report

    wanted = {p.point_id for p in spec.points}
    write_sweep_report(result.table[result.table["point_id"].isin(wanted)], out,
                       swept=spec.swept_keys, title=f"{spec_file.name} ({spec.study.name})")
    console.print(f"[green]report:[/green] {out / 'report.html'}", highlight=False, soft_wrap=True)
    if not result.all_ok:
        Console(stderr=True).print(
            f"[yellow]some points did not finish ({counts}); their rows say why (status, reason); "
            f"a rerun with the same --out runs the crashed ones again (exit status {RUN_FAILED})"
            "[/yellow]", highlight=False, soft_wrap=True)
        raise typer.Exit(RUN_FAILED)
