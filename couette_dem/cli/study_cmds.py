"""Sub-command ``study``: the figures and regime estimates of a finished (or running) sweep folder."""

from __future__ import annotations

import argparse

from .args import add_json
from .output import emit


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``study`` to the ``couette-dem`` parser."""
    s = sub.add_parser(
        "study",
        help="the figures and regime estimates of a sweep folder (Fig. 1, Fig. 2, friction law, Mohr-Coulomb)",
    )
    s.add_argument("folder", help="sweep folder (from couette-dem sweep)")
    add_json(s, "the omega_c estimate and the Mohr-Coulomb fit")
    s.set_defaults(func=cmd_study)


def cmd_study(args: argparse.Namespace) -> int:
    from couette_dem.presentation.text import fmt
    from couette_dem.studies.figures import study_report

    report = study_report(args.folder)

    def text(clean: dict) -> str:
        lines = [f"{clean['points']} finished points; figures: {', '.join(clean['figures']) or 'none'}"]
        mc = clean.get("mohr_coulomb")
        if mc:
            lines.append(
                f"Mohr-Coulomb: f_s = {fmt(mc['slope'])} [{fmt(mc['slope_low'])}, {fmt(mc['slope_high'])}] m x M g"
                f" + {fmt(mc['intercept'])} [{fmt(mc['intercept_low'])}, {fmt(mc['intercept_high'])}] N m;"
                f" intercept {'is' if mc['intercept_is_zero'] else 'is not'} zero; mu_eff {fmt(mc.get('mu_eff'))}"
            )
        pooled = (clean.get("omega_c") or {}).get("pooled") or {}
        for name, crit in (pooled.get("criteria") or {}).items():
            lines.append(
                f"omega_c by {name}: {fmt(crit.get('omega_c'))} rad/s, bracket [{fmt(crit.get('omega_low'))}, "
                f"{fmt(crit.get('omega_high'))}]{'' if crit.get('transition') else ' (' + str(crit.get('note')) + ')'}"
            )
        if clean.get("omega_c_note") and clean.get("omega_c"):
            lines.append(f"omega_c: {clean['omega_c_note']}")
        lines += [f"failed point {f['point']} (left out): {f.get('error')}" for f in clean.get("failed") or []]
        return "\n".join(lines)

    return emit(report, args.json, text)
