"""Help output in one clean style: ``RECORDING`` (not ``{recording}``) in usage lines, no ``<bool>`` on flags,
and, when stdout is not a terminal, plain text without hard wrapping at 80 columns (so it can be grepped).

typer's help renderer is adjusted here, in one place; each adjustment is skipped if typer changes shape.
"""

from __future__ import annotations

import sys

import typer


def tidy_help(app: typer.Typer) -> None:
    """Apply the help style to ``app`` (called once, before it runs)."""
    core = getattr(typer, "core", None)
    argument = getattr(core, "TyperArgument", None)
    option = getattr(core, "TyperOption", None)
    if argument is not None and hasattr(argument, "_usage_display_name"):

        def _usage_display_name(self) -> str:
            name = (self.metavar or self.name or "").upper()
            name = name if self.required else f"[{name}]"
            return name + ("..." if self.nargs != 1 else "")

        argument._usage_display_name = _usage_display_name
    if argument is not None and hasattr(argument, "display_name_raw"):
        argument.display_name_raw = property(lambda self: (self.metavar or self.name or "").upper())
    if option is not None and hasattr(option, "display_type_rich"):
        shown = option.display_type_rich

        def display_type_rich(self, ctx):
            return None if getattr(self, "is_flag", False) else shown(self, ctx)

        option.display_type_rich = display_type_rich
    if not sys.stdout.isatty():
        # piped or captured: plain click-style help, one line per option however long
        app.rich_markup_mode = None
        settings = dict(app.info.context_settings or {})
        settings.update(terminal_width=10_000, max_content_width=10_000)
        app.info.context_settings = settings
