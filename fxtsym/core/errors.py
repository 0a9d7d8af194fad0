"""The errors fxtsym raises for bad input.  Each message names the offending value and the rule it breaks."""


class FxtError(Exception):
    """Base class: an error the command line reports as one line, without a traceback."""


class InputError(FxtError, ValueError):
    """A value given by the user (an argument, a gain) breaks a documented rule."""


class ScenarioError(FxtError, ValueError):
    """A scenario file is malformed: the message gives the file, the key and the rule broken."""

    def __init__(self, file, key, rule):
        self.file, self.key, self.rule = str(file), key, rule
        super().__init__(f"{file}: [{key}] {rule}")


class FxtWarning(UserWarning):
    """Base class: a warning the command line prints as one line (``fxtsym <command>: warning: ...``)."""


class ScenarioWarning(FxtWarning):
    """A scenario value is accepted but suspicious: the message gives the file, the key and why."""

    def __init__(self, file, key, message):
        self.file, self.key, self.detail = str(file), key, message
        super().__init__(f"{file}: [{key}] {message}")


class PlantError(FxtError, ValueError):
    """A user-supplied plant (12)-(13) breaks an assumption of Section II.B."""


def is_real_number(value) -> bool:
    """True for a real number: int, float, a NumPy integer or floating scalar (not bool, complex, a date...)."""
    import numbers
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and type(value).__name__ != "bool_"


def positive_finite(name: str, value) -> float:
    """``value`` as a float if it is a positive finite number; else InputError naming it and the rule.

    A real number (see :func:`is_real_number`) or a string holding one ("3"); booleans, complex
    numbers, dates and other objects are refused."""
    import math
    if isinstance(value, str):
        try:
            v = float(value.strip())
        except ValueError:
            raise InputError(f"{name}={value!r} is not a number; rule: must be a positive finite number") from None
    elif is_real_number(value):
        try:
            v = float(value)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"{name}={value!r} is not a finite number; rule: must be a positive finite number") from None
    else:
        raise InputError(f"{name}={value!r} ({type(value).__name__}) is not a real number; rule: must be a positive "
                         f"finite number (int or float)")
    if not math.isfinite(v) or v <= 0:
        raise InputError(f"{name}={value!r} breaks the rule: must be a positive finite number")
    return v


def excerpt(value, limit: int = 80) -> str:
    """``repr(value)``, cut to about ``limit`` characters (with the length of what was cut): an error message
    quotes a bad value, never all of a 500 KB one."""
    try:
        text = repr(value)
    except Exception:                       # noqa: BLE001 (a broken __repr__ must not hide the error)
        text = f"<{type(value).__name__}>"
    text = " ".join(text.split())           # one line (a NumPy array's repr has newlines)
    if len(text) <= limit:
        return text
    n = f" of {len(value)} entries" if isinstance(value, (list, tuple, dict, str)) else ""
    return f"{text[:limit]}... ({len(text)} characters{n})"
