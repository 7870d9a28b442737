"""Exceptions raised when a model, a bridge run or a generation step is given bad input."""


class ModelError(ValueError):
    """A model file or its URDF is not usable; the message names the problem."""


class ModelFileError(ModelError):
    """The model file cannot be read: missing, malformed TOML, missing or unknown keys."""


class UnknownNameError(ModelError):
    """A joint or frame named in the model file does not exist in the URDF."""


class ParameterError(ModelError):
    """A physical parameter is out of range (for instance a non-positive mass or stiffness)."""


class DimensionError(ModelError):
    """A list in the model file has the wrong length for the joints it describes."""


class BridgeError(RuntimeError):
    """The Pinocchio-to-CasADi bridge cannot be built or did not run."""


class LogError(ValueError):
    """A run's log is incomplete, mixed with another run's, or written by other generated code."""


class BuildError(BridgeError):
    """A model's built executable is missing, was built from other inputs, or failed on a run."""


class Interrupted(BaseException):
    """A signal (SIGTERM, SIGHUP; SIGINT where a command stopped on it and says what it kept)
    asked the command to stop; like KeyboardInterrupt, not an error of the input, so not an
    Exception. ``detail``: what the command did before it stopped (one line), or empty."""

    def __init__(self, signum, detail=""):
        super().__init__(signum, detail)
        self.signum = signum
        self.detail = detail
