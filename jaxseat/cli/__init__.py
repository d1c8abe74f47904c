"""The jaxseat command line."""

from ._fit_foam import fit_foam_command as fit_foam_command
from ._fit_foam import run_fit_foam as run_fit_foam
from ._keys import config_reference_markdown as config_reference_markdown
from ._keys import format_keys as format_keys
from ._main import main as main
from ._summary import format_summary as format_summary
from ._summary import summarize as summarize

__all__ = ["run_fit_foam", "main"]
