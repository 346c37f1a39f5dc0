"""Errors the library raises about a named input, so that each front end can name it its own way.

A :class:`ParameterError` carries the parameter's name and a message template: in Python
its text names the parameter (``laws: every law asked for is a WOB law ...``), and a
command line, which knows which flag sets that parameter, prints the same message with
the flag (``--laws: ...``) through :meth:`ParameterError.for_flag`.
"""

from __future__ import annotations

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A bad value of the named parameter(s); ``template`` holds ``{name}`` where the name goes.

    ``parameter`` may name several, separated by ``/`` (``"start/stop"``): a front end
    names each of them.
    """

    def __init__(self, parameter: str, template: str) -> None:
        self.parameter = parameter
        self.template = template
        super().__init__(template.format(name=" and ".join(parameter.split("/"))))

    @classmethod
    def about(cls, parameter: str, text: str) -> ParameterError:
        """``"{name} " + text``: a message that starts with the parameter's name (``text`` taken literally)."""
        return cls(parameter, "{name} " + text.replace("{", "{{").replace("}", "}}"))

    def for_flag(self, aliases: dict[str, str] | None = None) -> str:
        """The message with each parameter named by its flag: ``aliases[name]``, else ``--name`` with dashes."""
        aliases = aliases or {}
        flags = [aliases.get(p, "--" + p.replace("_", "-")) for p in self.parameter.split("/")]
        return self.template.format(name="/".join(flags))
