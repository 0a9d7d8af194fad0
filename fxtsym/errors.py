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


class PlantError(FxtError, ValueError):
    """A user-supplied plant (12)-(13) breaks an assumption of Section II.B."""
