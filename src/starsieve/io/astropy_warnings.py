"""astropy, imported so that its warnings stay warnings.

astropy sends every warning of its own to its logger, which prints it (``WARNING: ... [astropy...]``) past
any ``warnings.catch_warnings`` a caller holds: the CLI keeps what the libraries warn of and says it in one
line, so astropy's routing is turned off where astropy is first imported.
"""

from __future__ import annotations

import importlib

__all__ = ["astropy_module"]


def astropy_module(name):
    """``importlib.import_module(name)`` (an astropy module), with astropy's warnings left to the warnings
    module."""
    module = importlib.import_module(name)
    from astropy import log
    from astropy.logger import LoggingError

    if log.warnings_logging_enabled():
        try:
            log.disable_warnings_logging()
        except LoggingError:  # someone else has replaced warnings.showwarning since: theirs stands
            pass
    return module
