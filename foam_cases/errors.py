"""The one error type of foam_cases, and the choice of log lines that explain a failure."""
from __future__ import annotations


class FoamError(RuntimeError):
    """An OpenFOAM case could not be written, meshed or run; the message says why, in one
    paragraph (plus the relevant log lines), and the command line prints it without traceback."""


class MeshError(FoamError):
    """The scene's geometry cannot be meshed at the requested cell size."""


def relevant_lines(text: str, n_tail: int = 12) -> str:
    """The FOAM FATAL block if there is one, else the last ``n_tail`` non-empty lines."""
    lines = [ln.rstrip() for ln in text.splitlines()]
    for k, ln in enumerate(lines):
        if "FOAM FATAL" in ln or "sigFpe::sigHandler" in ln:
            block = [x for x in lines[max(0, k - 3):k + 15] if x.strip()]
            return "\n".join("    " + x for x in block)
    tail = [x for x in lines if x.strip()][-n_tail:]
    return "\n".join("    " + x for x in tail)
