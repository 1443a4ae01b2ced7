"""`key.sub=value` overrides from Python values (the same strings the CLI takes)."""


def _yaml(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml(v) for v in value) + "]"
    return str(value)


def override_list(overrides):
    """None, a dict {"crowd.peds_max": 8} or a list of "key=value" strings -> list of strings.
    In a dict, "a__b" may stand for "a.b" (for **kwargs)."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        return [f"{str(k).replace('__', '.')}={_yaml(v)}" for k, v in overrides.items()]
    if isinstance(overrides, str):
        raise TypeError("overrides: pass a dict or a list of 'key=value' strings, not a string")
    return [str(o) for o in overrides]
