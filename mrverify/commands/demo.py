"""``mrverify demo``: the embedded Segway design (paper, Example 1) end to end."""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

from mrverify.design import load_embedded
from mrverify.io import atomic_write_text

logger = logging.getLogger(__name__)


def run_demo(args) -> int:
    from mrverify.commands.sets import sets_json, sets_table
    from mrverify.commands.simulate import summarise
    from mrverify.plots import design_figures
    from mrverify.studies import run_one
    from mrverify.tube.sets_for_design import compute_sets

    out = Path(args.out)
    design = load_embedded()
    logger.info("demo: embedded design %s (%s)", design.name, design.description)
    ds = compute_sets(design)
    atomic_write_text(out / "sets.json", json.dumps(sets_json(ds), indent=1) + "\n")
    sys.stdout.write(sets_table(ds) + "\n")

    runs, texts, all_ok = {}, [], True
    for controller in ("proposed", "linear-mpc"):
        traj, label = run_one(design, controller, duration=args.duration)
        text, ok = summarise(traj, design, label)
        texts.append(text)
        all_ok &= ok if controller == "proposed" else True
        traj.to_csv(out / f"trajectory_{controller}.csv", design)
        runs[label] = traj
    sys.stdout.write("\n".join(texts) + "\n")
    figures = design_figures(runs, design, out, stem=design.name)
    files = [out / "sets.json", *(out / f"trajectory_{c}.csv" for c in ("proposed", "linear-mpc")),
             *figures]
    sys.stdout.write("\nfiles written:\n" + "".join(f"  {p}\n" for p in files))
    sys.stdout.write("note: 'certify' and 'check' (certificates of Theorem 1) are not part of this "
                     "release; nothing here is a proof of Theorem 1.\n")
    return 0 if all_ok else 1
