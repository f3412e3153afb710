"""Text report of a fiber-bundle run (``couette-dem fbm``): strengths and loads in units of the
thresholds' scale, per fiber."""

from __future__ import annotations

from couette_dem.presentation.text import fmt


def bundle_lines(summary: dict) -> str:
    """The lines ``fbm`` prints of a JSON-ready :func:`couette_dem.fbm.summarize` result."""
    st, ln, tail, bursts = summary["strength"], summary["lognormal"], summary["load_tail"], summary["bursts"]
    lines = [
        f"{summary['sharing']} sharing, N = {summary['fibers']}, M = {summary['bundles']}, "
        f"thresholds {summary['thresholds']}, seed {summary['seed']}",
        f"strength S/N: mean {fmt(st['mean'])}, std {fmt(st['std'])}, skewness {fmt(st['skewness'])}",
    ]
    if ln:
        ev = summary["evidence"]
        lines.append(
            f"shifted log-normal: sigma {fmt(ln['sigma'])}, f0 {fmt(ln['f0'])}, fbar {fmt(ln['fbar'])}, "
            f"KS p {fmt(ln['ks_pvalue'])}; Gaussian KS p {fmt(summary['gaussian']['ks_pvalue'])}; "
            f"shape: {summary['preferred']} (D = {fmt(ev['statistic'])}, threshold {fmt(ev['threshold'])})"
        )
        if ln.get("ci"):
            ci, how = ln["ci"], ln["ci_method"]["method"]
            lines.append(
                "95 % intervals ("
                + how
                + "): "
                + ", ".join(f"{k} [{fmt(ci[k][0])}, {fmt(ci[k][1])}]" for k in ("sigma", "f0", "fbar", "skewness"))
            )
    if tail:
        lines.append(
            f"loads before final rupture, above their mean ({tail['n']} loads): exponential rate "
            f"{fmt(tail['rate'])}/mean; stretched exponential beta {fmt(tail['beta'])} "
            f"+- {fmt(tail['beta_stderr'])}"
        )
    lines.append(
        f"bursts: exponent {fmt(bursts.get('exponent'))} over sizes [{bursts['dmin']}, {bursts['dmax']}]"
        f", mean final cascade {fmt(bursts['final_mean'])} fibers"
    )
    lines.append(f"elapsed {fmt(summary['elapsed_s'])} s")
    return "\n".join(lines)
