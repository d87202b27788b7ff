"""How a command that fails says so, one shape for every command and every kind of failure:
one paragraph on stderr, an exit status (2 bad input or a usage error, 130 interrupted, 3 a
bug in dodgeshade) and, when the command line asked for --json, one JSON object on stdout,

    {"error": "...", "exit": 2, "kind": "input", "command": "dodgeshade render", "path": "...", "where": null}

so that a pipeline reading the JSON gets an answer either way. `kind` is "usage" (the
command line itself: an unknown option, a value click refuses), "input" (a config, script,
asset, path or value dodgeshade refuses), "memory" (more than this machine allows),
"interrupted" or "internal" (with the file holding the traceback)."""

from __future__ import annotations

import errno
import json
import os
import sys

from dodgeshade.errors import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, UserError

PATH_ERRORS = {
    errno.ENAMETOOLONG: "the path is longer than this file system allows (a name part or the whole)",
    errno.ELOOP: "the path runs into a loop of symbolic links",
}


# Whether this command has already printed its answer as JSON (play's summary, then Ctrl-C's
# exit 130): its failure then adds no second object, so stdout stays one JSON document.
_answered = False


def begin_command() -> None:
    global _answered
    _answered = False


def answered_in_json() -> None:
    global _answered
    _answered = True


class Failure(Exception):
    """A command's failure, worded and classed (see the module's docstring)."""

    def __init__(self, text: str, exit_code: int, kind: str, prefix: str = "", **fields):
        super().__init__(text)
        self.text, self.exit_code, self.kind, self.prefix = text, exit_code, kind, prefix
        self.fields = fields

    @classmethod
    def of_user_error(cls, exc: UserError) -> Failure:
        kind = "interrupted" if exc.exit_code == EXIT_INTERRUPTED else "input"
        return cls(str(exc), exc.exit_code, kind, "error: ", path=exc.path, where=exc.where)

    @classmethod
    def of_usage_error(cls, exc) -> Failure:
        """A click.ClickException (a usage error: a missing argument, an unknown option, a value
        of the wrong type), in the project's words: "COMMAND: what; see COMMAND --help"."""
        ctx = getattr(exc, "ctx", None)
        if type(exc).__name__ == "NoArgsIsHelpError" and ctx is not None:  # click's message is the whole help
            names = ctx.command.list_commands(ctx) if hasattr(ctx.command, "list_commands") else []
            message = "no command given" + (f" (the commands: {', '.join(names)})" if names else "")
        else:
            message = " ".join(exc.format_message().split()).rstrip(".")
        if ". Did you mean " in message:  # click's suggestion, as a clause of the one sentence
            message = message.replace(". Did you mean ", " (did you mean ", 1) + ")"
        if message[:2].istitle():  # "Invalid value ...", "No such option ...": mid-sentence here
            message = message[0].lower() + message[1:]
        command = ctx.command_path if ctx is not None else "dodgeshade"
        return cls(
            f"{command}: {message}; see `{command} --help`.", EXIT_BAD_INPUT, "usage", "error: ", command=command
        )

    @classmethod
    def of_path_error(cls, exc: OSError) -> Failure | None:
        """An OSError that only a path the user gave can cause (a name too long, a loop of
        symbolic links), wherever the system met it: a bad input, said as one. None: another."""
        reason = PATH_ERRORS.get(exc.errno)
        if reason is None:
            return None
        name = os.fsdecode(exc.filename) if exc.filename is not None else None
        shown = name if name is None or len(name) <= 120 else f"{name[:60]}...{name[-40:]} ({len(name)} characters)"
        where = f"{shown}: " if shown else ""
        return cls(
            f"{where}{reason}; give a path that names a file or folder.",
            EXIT_BAD_INPUT,
            "input",
            "error: ",
            path=shown,
            where=None,
        )

    @classmethod
    def out_of_memory(cls, exc: MemoryError) -> Failure:
        detail = f" ({exc})" if str(exc) else ""
        return cls(
            f"ran out of memory{detail}; the run is not complete. Use a smaller --size, fewer --samples or "
            "--workers, or free memory, and run it again.",
            EXIT_BAD_INPUT,
            "memory",
            "error: ",
        )

    @classmethod
    def internal(cls, exc: BaseException, debug: bool = False) -> Failure:
        from dodgeshade.internal_error import save_internal_error

        line, where = save_internal_error(exc, debug)
        return cls(line, EXIT_INTERNAL, "internal", traceback=where)

    def object(self, argv: list[str]) -> dict:
        out = {"error": self.text, "exit": self.exit_code, "kind": self.kind, "command": command_of(argv)}
        out.update(self.fields)
        return out

    def report(self, argv: list[str]) -> int:
        """Say it (stderr; with --json also stdout) and return the exit status."""
        print(self.prefix + self.text, file=sys.stderr, flush=True)
        if wants_json(argv) and not _answered:
            print(json.dumps(self.object(argv), indent=2), flush=True)
        return self.exit_code


def _options(argv: list[str]) -> list[str]:
    return argv[: argv.index("--")] if "--" in argv else argv


def wants_json(argv: list[str]) -> bool:
    """Whether the command line asks for JSON (its answer, or its failure, on stdout)."""
    return "--json" in _options(argv)


def command_of(argv: list[str]) -> str:
    """`dodgeshade COMMAND [SUBCOMMAND]` as far as the command line names one."""
    words = [a for a in _options(argv) if not a.startswith("-")]
    return " ".join(["dodgeshade", *words[:2]] if words[:1] == ["golden"] else ["dodgeshade", *words[:1]])
