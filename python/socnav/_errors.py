"""socnav's exceptions. The C++ extensions raise these for the engine's errors (core/error.h),
with the one-line message the CLI prints after ``socnav: error:``."""


class Error(Exception):
    """Any error socnav reports (a bad config, map, checkpoint or argument)."""


class ConfigError(Error, ValueError):
    """A configuration key, type or value that is not valid (an unknown override key, ...)."""


class InputError(Error, ValueError):
    """A bad input file: a corrupt map or image, a checkpoint of another architecture, ..."""


class MissingFileError(InputError, FileNotFoundError):
    """An input file (map, scene set, config, checkpoint) that does not exist."""


class UsageError(Error, ValueError):
    """A bad argument: an action array of the wrong shape or dtype, step() before reset(), ..."""
