"""The generic implementation every functionality type runs in the symbolic world unless the type
has one of its own (built-in or plug-in) that runs there.

It does what the domain says a functionality of that type does, as far as data flow and time go:
it consumes its inputs (an input that stops arriving fails it, as any instance), produces a sample
on each output ``rate`` times per second, and a terminating one reports done ``duration`` seconds
after it started. With a ``fail_rate`` it fails by itself after an exponentially distributed time,
drawn from the run's seed, the instance and the tick it started at (so a run is the same in every
process and every time; the runtime's base class fails it, :mod:`peisplan.execute.runtime`). Its
settings (:meth:`peisplan.worlds.symbolic.Symbolic.settings`) give it the duration and the failure time.
"""

from __future__ import annotations

import functools

from ...execute.runtime import EPS, Functionality


class Generic(Functionality):
    """A functionality type that runs as data flow and time only (see the module text)."""

    worlds = ("symbolic",)
    rate = 10.0

    @classmethod
    def alarms(cls, instance, settings: dict) -> tuple:
        """It steps when it is done or fails, whatever its rate."""
        out = list(super().alarms(instance, settings))
        if instance.terminating and settings.get("duration") is not None:
            out.append(settings["duration"])
        return tuple(out)

    def on_start(self) -> None:
        self.samples = 0
        self._next_sample = self.started_at

    def step(self) -> None:
        elapsed = self.now - self.started_at
        if self.now >= self._next_sample - EPS:
            self.samples += 1
            self._next_sample += 1.0 / self.rate
            heard = [
                value.get("seq") if isinstance(value, dict) else None
                for value in (self.get(port) for port in self.inputs)
            ]
            for port in self.outputs:
                self.put(port, {"seq": self.samples, "in": heard} if self.inputs else {"seq": self.samples})
        duration = self.settings.get("duration")
        if self.instance.terminating and duration is not None and elapsed >= duration - EPS:
            self.done(f"done after {duration:g} s")


@functools.cache
def generic_class(ftype: str, rate: float, timeout: float) -> type:
    """The generic implementation of ``ftype`` at ``rate`` samples per second, with inputs allowed
    to stay silent for ``timeout`` seconds (more than the slowest producer's period)."""
    return type(
        f"Generic[{ftype}]",
        (Generic,),
        {
            "rate": rate,
            "timeout": timeout,
            "first_timeout": max(Functionality.first_timeout, timeout),
            "__doc__": f"The generic implementation of {ftype}.",
        },
    )
