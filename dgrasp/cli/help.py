"""The command line's frame: plain help text (usage with SPEC-style names, every option with its metavar and its
default in full, no `<bool>` or `{spec}` placeholders) and errors as one line with their exit status.

0 success; 1 an internal error (one line; the traceback goes to run.json when there is a run folder, and to
stderr with DGRASP_DEBUG=1), or the disk failed (full, over quota, read-only: one line saying what was kept and
how to resume); 2 bad input (spec, option, path: one line, nothing written); 3 some trials of a batch errored
(the rest are results); 130 interrupted (SIGINT or SIGTERM).
"""

from __future__ import annotations

import os
import sys

import typer
from typer._click import Context, HelpFormatter
from typer._click.exceptions import ClickException, NoArgsIsHelpError, UsageError  # typer 0.29 vendors click
from typer.core import TyperCommand, TyperGroup

from dgrasp.errors import InputError, StorageError, is_storage_error, one_line
from dgrasp.spec import SpecError


def _argument_name(param) -> str:
    name = param.metavar or param.name.upper()
    return f"{name} ..." if param.nargs != 1 else name


def _option_name(param) -> str:
    names = ", ".join(sorted(param.opts, key=lambda o: (o.startswith("--"), o)))
    if param.is_flag:
        return names
    metavar = param.metavar
    if metavar is None:
        desc = getattr(param, "type_descriptor", None)
        choices = desc.choices if desc is not None and desc.is_choice else None
        metavar = "|".join(str(getattr(c, "value", c)) for c in choices) if choices else "VALUE"
    return f"{names} {metavar}"


def _default(param) -> str:
    if isinstance(param.show_default, str):
        return param.show_default
    if param.is_flag or param.default is None or param.show_default is False:
        return ""
    value = param.default
    return str(getattr(value, "value", value))


def _option_help(param) -> str:
    text = param.help or ""
    lo, hi = getattr(param, "min", None), getattr(param, "max", None)
    if lo is not None or hi is not None:
        text += f" ({' to '.join(str(v) for v in (lo, hi) if v is not None)}{' or more' * (hi is None)})"
    default = _default(param)
    return f"{text}  [default: {default}]" if default else text


def _paragraphs(formatter: HelpFormatter, text: str) -> None:
    formatter.write_paragraph()
    with formatter.indentation():
        for i, para in enumerate(p for p in (text or "").split("\n\n") if p.strip()):
            if i:
                formatter.write_paragraph()
            formatter.write_text(" ".join(para.split()))


class PlainCommand(TyperCommand):
    """A command whose --help is plain text: usage, description, arguments, options with defaults."""

    def format_help(self, ctx: Context, formatter: HelpFormatter) -> None:
        args = [p for p in self.get_params(ctx) if p.param_type_name == "argument"]
        opts = [p for p in self.get_params(ctx) if p.param_type_name == "option" and not p.hidden]
        formatter.write_usage(ctx.command_path, " ".join([*(_argument_name(a) for a in args), "[OPTIONS]"]))
        _paragraphs(formatter, self.help or "")
        if args:
            with formatter.section("Arguments"):
                formatter.write_dl([(_argument_name(a), a.help or "") for a in args])
        with formatter.section("Options"):
            formatter.write_dl([(_option_name(o), _option_help(o)) for o in opts])


class CommandLine(TyperGroup):
    """The `dgrasp` group: plain help, and every error as one line with its exit status."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        for command in self.commands.values():  # every command, however it was declared, gets plain help
            if type(command) is TyperCommand:
                command.__class__ = PlainCommand

    def format_help(self, ctx: Context, formatter: HelpFormatter) -> None:
        formatter.write_usage(ctx.command_path, "COMMAND [ARGS]... | --version | --help")
        _paragraphs(formatter, self.help or "")
        with formatter.section("Commands"):
            rows = [(name, cmd.get_short_help_str(limit=200)) for name, cmd in self.commands.items() if not cmd.hidden]
            formatter.write_dl(rows)
        opts = [p for p in self.get_params(ctx) if p.param_type_name == "option" and not p.hidden]
        with formatter.section("Options"):
            formatter.write_dl([(_option_name(o), _option_help(o)) for o in opts])
        formatter.write_paragraph()
        formatter.write_text(f"Run '{ctx.command_path} COMMAND --help' for a command's options.")

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        from dgrasp.jobs import sigterm_as_interrupt

        with sigterm_as_interrupt():
            code = self._run(args, prog_name, complete_var, **extra)
        if standalone_mode:
            sys.exit(code)
        return code

    def _run(self, args, prog_name, complete_var, **extra) -> int:
        try:
            code = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except NoArgsIsHelpError as exc:
            typer.echo(exc.ctx.get_help())
            code = 0
        except UsageError as exc:
            where = exc.ctx.command_path if exc.ctx is not None else "dgrasp"
            typer.echo(f"{where}: {exc.format_message()}", err=True)
            code = 2
        except ClickException as exc:
            typer.echo(f"dgrasp: {exc.format_message()}", err=True)
            code = exc.exit_code
        except typer.Abort:
            code = 130
        except (SpecError, InputError) as exc:
            typer.echo(str(exc), err=True)
            code = 2
        except KeyboardInterrupt:
            code = 130
        except StorageError as exc:
            typer.echo(f"dgrasp: {exc}", err=True)
            code = 1
        except Exception as exc:
            if os.environ.get("DGRASP_DEBUG") == "1":
                raise
            if is_storage_error(exc):
                typer.echo(f"dgrasp: {exc.filename or 'a file'}: {exc.strerror}", err=True)
            else:
                internal_error(exc)
            code = 1
        return code if isinstance(code, int) else 0


def internal_error(exc: BaseException) -> None:
    """One line on stderr for a bug or an environment failure; the traceback goes where it can be read later."""
    folder = getattr(exc, "run_folder", None)
    if folder is not None:
        typer.echo(f"dgrasp: internal error: {one_line(exc)} (traceback in {folder}/run.json)", err=True)
    else:
        typer.echo(f"dgrasp: internal error: {one_line(exc)} (DGRASP_DEBUG=1 shows the traceback)", err=True)
