"""What ``optseek COMMAND --help`` says beyond each flag's own help: every default, examples, and the flag meant.

* :class:`HelpFormatter` appends ``(default: X)`` to every option whose help does not say its default
  already, and for an option whose default is unset it says what unset means (:data:`UNSET`);
* :data:`EXAMPLES` are each command's examples, shown under its help (``tests/cli/test_help.py`` parses
  every one with the real parser, so an example cannot name a flag that does not exist);
* :class:`Parser` turns an unknown flag into the command's own usage, with the nearest flag it has.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from typing import Any, NoReturn

__all__ = ["EXAMPLES", "UNSET", "HelpFormatter", "Parser", "examples_epilog", "suggest"]

#: What an option left unset means, by its ``dest`` (the help says ``(default: ...)`` with it).
UNSET: dict[str, str] = {
    "r_max": "no bound on |r|",
    "slew_max": "no bound on |r(k) - r(k-1)|",
    "plot": "no figure",
    "plots": "no figures written",
    "population": "the nominal loop only",
    "d": "every d of the problem's d_range",
    "k0": "the method's own",
    "delta": "the method's own",
    "order": "the method's own",
    "orders": "the --order given",
    "vibration_level": "no bound on the residual vibration",
    "k_target": "the design set's minimum",
    "members": "the first --count members",
    "count": "every member",
    "design": "give --design or --method",
    "method": "give --design or --method",
    "horizon": "automatic: 100, doubled while it is too short",
    "band_margin": "0 (automatic for a population with declared modes)",
}


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """argparse's formatter, keeping descriptions and epilogs as written, with every default said.

    Parameters
    ----------
    prog : str
        The program's name (argparse passes it).
    *args, **kwargs
        argparse's formatter options.
    """

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.help is argparse.SUPPRESS or not action.option_strings or "default" in text.lower():
            return action.help
        if isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):
            return action.help  # a switch: off unless given, which its help says
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)) or action.required:
            return action.help
        if action.default is None:
            return f"{text} (default: {UNSET.get(action.dest, 'not set')})"
        if isinstance(action, argparse.BooleanOptionalAction):
            return f"{text} (default: {'on' if action.default else 'off'})"
        default = ",".join(map(str, action.default)) if isinstance(action.default, (list, tuple)) else action.default
        return f"{text} (default: {default})"


#: Each command's examples (``optseek COMMAND --help`` shows them).
EXAMPLES: dict[str, tuple[str, ...]] = {
    "inverse": (
        "optseek inverse zero_order --problem stw",
        "optseek inverse taylor --problem stw --order 2 --d 1 --json",
    ),
    "reproduce": ("optseek reproduce", "optseek reproduce --plots figures --json"),
    "problems": ("optseek problems",),
    "min-ks": (
        "optseek min-ks --problem stw --r-max 2",
        "optseek min-ks --problem ieej_hdd --r-max 3 --horizon 100 --json",
        "optseek min-ks --problem stw --r-max 2 --objective energy --band-margin 0.5 --plot seek.png",
        "optseek min-ks --problem stw --population problems/populations/stw-gain.toml --r-max 2 --horizon 200",
        "optseek min-ks --problem ieej_hdd --population problems/populations/hdd-resonance-12.toml --r-max 3 "
        "--intersample 16",
    ),
    "robustness": ("optseek robustness --problem stw --r-max 2 --sensitivity 0.001,0.01,0.05",),
    "tradeoff": ("optseek tradeoff --problem stw --plot tradeoff.png",),
    "bench": ("optseek bench --quick", "optseek bench --json > bench.json"),
    "study": (
        "optseek study run problems/studies/smoke.toml --out study",
        "optseek study status study",
    ),
    "design-inverse": (
        "optseek design-inverse --problem stw --population problems/populations/stw-gain.toml --order 8 --method lp",
    ),
    "verify": ("optseek verify --problem stw --population problems/populations/stw-gain.toml --design input.json",),
    "adapt": (
        "optseek adapt --problem stw --population problems/populations/stw-gain.toml --law ident --seeks 10 --count 5",
    ),
    "schema": ("optseek schema min-ks", "optseek schema study status"),
    "multirate": (
        "optseek multirate --problem ieej_hdd --r-max 3 --u-max 0.03",
        "optseek multirate --problem ieej_hdd --r-max 3 --u-max 0.03 --rates 2 --intersample off --json",
    ),
    "export": (
        "optseek export --problem stw --method zero_order --format q15 --check",
        "optseek export --problem stw --design design.json --format q31 --out c/",
    ),
}


def examples_epilog(command: str) -> str | None:
    """The ``examples:`` block of ``command``'s help, or ``None`` when it has none.

    Parameters
    ----------
    command : str
        The command's name.

    Returns
    -------
    str or None
    """
    lines = EXAMPLES.get(command)
    return None if not lines else "examples:\n" + "\n".join(f"  {x}" for x in lines)


def suggest(word: str, choices: list[str]) -> str | None:
    """The choice nearest ``word`` (a misspelled flag), or ``None`` when none is close.

    Parameters
    ----------
    word : str
        What was typed (``--r-mx``, ``--r-mx=2``).
    choices : list of str
        What could have been meant.

    Returns
    -------
    str or None
    """
    close = difflib.get_close_matches(word.split("=", 1)[0], choices, n=1, cutoff=0.6)
    return close[0] if close else None


class Parser(argparse.ArgumentParser):
    """The top-level parser: an unknown flag is reported by its command, with the flag it most resembles.

    Parameters
    ----------
    *args, **kwargs
        :class:`argparse.ArgumentParser`'s.
    """

    def parse_args(self, args: Any = None, namespace: Any = None) -> Any:
        ns, extra = self.parse_known_args(args, namespace)
        if extra:
            sub = self._command_parser(getattr(ns, "command", None))
            target = sub if sub is not None else self
            flags = sorted(s for a in target._actions for s in a.option_strings)
            hints = [f"{x}: did you mean {m}?" for x in extra if x.startswith("-") and (m := suggest(x, flags))]
            msg = f"unrecognized arguments: {' '.join(extra)}"
            target.error(msg + ("; " + "; ".join(hints) if hints else f"; see optseek {ns.command} --help"))
        return ns

    def _command_parser(self, command: str | None) -> argparse.ArgumentParser | None:
        for a in self._actions:
            if isinstance(a, argparse._SubParsersAction) and command in a.choices:
                return a.choices[command]
        return None

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")
