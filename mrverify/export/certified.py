"""What an export is made of: a certificate the checker verifies, its design, and the data.

:func:`load_for_export` refuses (:class:`~mrverify.errors.BadInput`, exit 2, naming the file)
a certificate that the independent checker (:func:`mrverify.check.check_certificate`, as
``mrverify check`` runs it, through the certified runtime's
:func:`~mrverify.runtime.load_certified`) does not verify with ``theorem_1`` proved, a design
whose bytes differ from the ones the certificate records, and a design the exported low level
cannot run (more than one input). Everything the export writes comes from the returned
:class:`ExportInputs`: the plan monitor's row table (:func:`mrverify.runtime.data.monitor_table`,
the one builder the runtime reads too) and the certified runtime's low level
(:class:`~mrverify.control.low_level.cbf_qp.CbfQp` with the certified sampled-data margin).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from mrverify.errors import BadInput

__all__ = ["ExportInputs", "load_for_export"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ExportInputs:
    """A verified certificate's data, ready to be written as code.

    Attributes
    ----------
    certificate : str
        The certificate file.
    design_file : str
        The design file the checker verified against.
    design : mrverify.design.schema.Design
        That file's design (loaded from the same bytes whose SHA-256 was compared).
    table : mrverify.runtime.data.MonitorTable
        The plan monitor's rows, intervals and hashes.
    qp : mrverify.control.low_level.cbf_qp.CbfQp
        The one-input closed-form low level (today's controller's).
    form : mrverify.control.low_level.protocol.KernelForm
        Its closed form: rows, their compiled evaluator (whose text is exported), c1, U.
    V_rows, V_rhs : tuple of float
        The input set V as ``V_rows[i] * v <= V_rhs[i]`` (one input): nearest doubles of the
        certificate's rows and the monitor table's k = 0 right-hand sides (``E_0 = {0}``, so
        they are V's own, rounded down); the fallback projects onto this interval.
    K_nearest : tuple of float
        The certified tube gain (one row) rounded to nearest, for the fallback's ``v_bar + K x``.
    margin : float
        The sampled-data margin nu every CBF row of the low level is tightened by.
    """

    certificate: str
    design_file: str
    design: object
    table: object
    qp: object
    form: object
    V_rows: tuple[float, ...]
    V_rhs: tuple[float, ...]
    K_nearest: tuple[float, ...]
    margin: float

    @property
    def comment_name(self) -> str:
        """The design's name as the generated code's comments and docstrings show it.

        The name is free text in the design file; here every character other than a letter,
        a digit or one of `` -_.,()`` becomes ``_``, so that nothing in it can close a C
        comment or a Python docstring.

        Examples
        --------
        >>> import types
        >>> bad = types.SimpleNamespace(design=types.SimpleNamespace(name="x */ 'q' y"))
        >>> ExportInputs.comment_name.fget(bad)
        'x __ _q_ y'
        """
        return "".join(c if c.isascii() and (c.isalnum() or c in " -_.,()") else "_"
                       for c in self.design.name)


def load_for_export(certificate: str | Path, design: str | Path | None = None) -> ExportInputs:
    """Verify ``certificate`` with the checker and gather what the export writes.

    The gate is the certified runtime's own (:func:`mrverify.runtime.load_certified` with
    ``theorem_1``): the design's SHA-256, the checker's verdict, ``theorem_1`` proved, and the
    low level with the certified margin are decided in one place.

    Parameters
    ----------
    certificate : path
    design : path, optional
        The design file (default: the path the certificate records, as ``mrverify check``).

    Raises
    ------
    BadInput
        Naming the file: unreadable, rejected by the checker, ``theorem_1`` (or a claim it
        rests on) not proved, the design's SHA-256 differs, or more than one input.
    """
    from mrverify.runtime import load_certified

    cert = str(certificate)
    try:
        rt = load_certified(certificate, design, theorem="theorem_1")
    except BadInput as exc:
        raise BadInput(f"not exported: {exc}") from None
    table, dsg = rt.table, rt.design
    if dsg.d != 1 or table.d != 1:
        raise BadInput(f"{cert}: not exported: the design has {dsg.d} inputs; the exported low "
                       "level is the one-input closed-form CLF-CBF QP")
    form, why = rt.low_level.kernel_form()
    if form is None:
        raise BadInput(f"{cert}: not exported: {why}")
    v_rows = tuple(r for r in table.rows if r.kind == "input" and r.k == 0)
    logger.info("%s: verified (theorem_1 proved); %d monitor rows, low level rows %s", cert,
                len(table.rows), list(form.rows.names))
    return ExportInputs(certificate=cert, design_file=rt.design_file, design=dsg, table=table,
                        qp=rt.low_level, form=form,
                        V_rows=tuple(float(r.coeffs_exact[0]) for r in v_rows),
                        V_rhs=tuple(r.rhs for r in v_rows),
                        K_nearest=tuple(float(k) for k in table.K_exact[0]), margin=rt.margin)
