"""The sweep file (apps/sweep/README.md): reading it, checking every key, and checking the
`space` against the train config through `socnav train --print-config` before any trial runs."""

import concurrent.futures
import difflib
import math
import os
import re
import subprocess

import yaml


class SweepError(Exception):
    """Bad input: printed as one `socnav: error: ...` line, exit status 2."""


def near(key, valid):
    m = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.6)
    return f" (did you mean '{m[0]}'?)" if m else ""


def yaml_value(v):
    """A value as text that socnav's `key=value` (parsed as YAML) reads back as the same value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return "null"
    if isinstance(v, float):
        s = repr(v)
        if "e" in s and "." not in s.split("e")[0]:  # 1e-05 -> 1.0e-05 (YAML 1.1 floats)
            s = s.replace("e", ".0e", 1)
        return s
    if isinstance(v, (list, dict)):
        return yaml.safe_dump(v, default_flow_style=True, width=10**6).strip()
    return str(v)


# Every key of the sweep file: name -> (default, description of the type). A nested map lists
# its own keys the same way.
OBJECTIVE_KEYS = {"metric": "validation_sr", "reduce": "best", "direction": "maximize", "k": 3}
PRUNER_KEYS = {"type": "none", "warmup_steps": 0, "startup_trials": 2}
BUDGET_KEYS = {"steps": 0, "minutes": 0}
SAMPLER_KEYS = {"type": "tpe", "seed": None, "startup_trials": 10}
TOP_KEYS = {
    "name": None, "base": None, "overrides": {}, "space": None, "sampler": "tpe", "trials": None,
    "seeds": 1, "seed_keys": ["train.seed", "env.seed", "learner.seed", "replay.seed"],
    "trial_budget": {}, "objective": {}, "pruner": {}, "storage": "", "enqueue": [],
    "lease_seconds": 60,
}
PARAM_KEYS = {
    "float": {"type", "low", "high", "log", "step", "also"},
    "int": {"type", "low", "high", "log", "step", "also"},
    "categorical": {"type", "choices", "also"},
}
# The pooled fields of a validation.jsonl line that an objective can name (validation_<field>).
METRICS = ("validation_sr", "validation_co", "validation_to", "validation_psv", "validation_ts")
# Keys the sweep itself sets on every trial (the thread share).
THREAD_KEYS = ("train.threads", "env.threads", "learner.torch_threads")


class Param:
    """One dimension of the space: an Optuna distribution over one train config key (and the
    `also` keys, which get the same value)."""

    def __init__(self, key, spec, where):
        self.key = key
        self.where = where
        if not isinstance(spec, dict):
            raise SweepError(f"{where}: expected a map such as {{type: float, low: .., high: ..}}")
        kind = spec.get("type")
        if kind not in PARAM_KEYS:
            raise SweepError(f"{where}.type: '{kind}' is not one of: float, int, categorical"
                             + (near(str(kind), PARAM_KEYS) if kind is not None else ""))
        for k in spec:
            if k not in PARAM_KEYS[kind]:
                raise SweepError(f"{where}: unknown key '{k}' for type {kind}"
                                 + near(str(k), PARAM_KEYS[kind]))
        self.type = kind
        also = spec.get("also", [])
        if isinstance(also, str):
            also = [also]
        if not isinstance(also, list) or not all(isinstance(a, str) and a for a in also):
            raise SweepError(f"{where}.also: expected a list of train config keys")
        self.also = also
        self.log = False
        self.step = None
        self.choices = None
        self.encoded = None
        if kind == "categorical":
            choices = spec.get("choices")
            if not isinstance(choices, list) or not choices:
                raise SweepError(f"{where}.choices: expected a non-empty list")
            texts = [yaml_value(c) for c in choices]
            if len(set(texts)) != len(texts):
                raise SweepError(f"{where}.choices: a value appears twice")
            self.choices = choices
            # Optuna takes None, bool, int, float and str; a list or a map (learner.hidden:
            # [64, 64]) goes to it as its YAML text.
            self.encoded = [c if not isinstance(c, (list, dict)) else yaml_value(c)
                            for c in choices]
            return
        for bound in ("low", "high"):
            if bound not in spec:
                raise SweepError(f"{where}: missing '{bound}'")
            v = spec[bound]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise SweepError(f"{where}.{bound}: expected a number, got {v!r}")
            if kind == "int" and (isinstance(v, float) and not v.is_integer()):
                raise SweepError(f"{where}.{bound}: expected an integer for type int, got {v!r}")
        self.low, self.high = spec["low"], spec["high"]
        if kind == "int":
            self.low, self.high = int(self.low), int(self.high)
        else:
            self.low, self.high = float(self.low), float(self.high)
        if self.low > self.high:
            raise SweepError(f"{where}: low {self.low} is above high {self.high}")
        self.log = spec.get("log", False)
        if not isinstance(self.log, bool):
            raise SweepError(f"{where}.log: expected true or false, got {self.log!r}")
        if self.log and self.low <= 0:
            raise SweepError(f"{where}: a log range must be above 0, this one goes from "
                             f"{self.low} to {self.high}")
        if "step" in spec and spec["step"] is not None:
            step = spec["step"]
            if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0:
                raise SweepError(f"{where}.step: expected a number above 0, got {step!r}")
            if kind == "int" and isinstance(step, float) and not step.is_integer():
                raise SweepError(f"{where}.step: expected an integer for type int, got {step!r}")
            if self.log:
                raise SweepError(f"{where}: step and log cannot go together")
            self.step = int(step) if kind == "int" else float(step)

    def distribution(self):
        import optuna.distributions as d
        if self.type == "categorical":
            return d.CategoricalDistribution(self.encoded)
        if self.type == "int":
            return d.IntDistribution(self.low, self.high, log=self.log, step=self.step or 1)
        return d.FloatDistribution(self.low, self.high, log=self.log, step=self.step)

    def decode(self, value):
        """Optuna's value -> the config value."""
        if self.type == "categorical":
            return self.choices[self.encoded.index(value)] if value in self.encoded else value
        return value

    def encode(self, value):
        if self.type == "categorical":
            for c, e in zip(self.choices, self.encoded):
                if yaml_value(c) == yaml_value(value):
                    return e
        return value

    def grid(self):
        """Every value of a grid dimension: the choices, or the stepped range."""
        if self.type == "categorical":
            return list(self.encoded)
        if self.type == "int" and (self.step or not self.log):
            return list(range(self.low, self.high + 1, self.step or 1))
        if self.type == "float" and self.step:
            n = int(math.floor((self.high - self.low) / self.step + 1e-9))
            return [round(self.low + i * self.step, 12) for i in range(n + 1)]
        raise SweepError(f"{self.where}: the grid sampler needs categorical or stepped values "
                         "(add step:, or use sampler: random or tpe)")

    def probes(self):
        """Values that `socnav train --print-config` checks: the ends of the range (and a value
        in between that is not a round number, so a float range on an integer key shows), or
        every choice."""
        if self.type == "categorical":
            return list(self.choices)
        if self.type == "int":
            return [self.low, self.high]
        mid = self.low + 0.37 * (self.high - self.low)
        if self.step:
            mid = self.low + self.step * math.floor((mid - self.low) / self.step)
        return [self.low, self.high, mid] if mid not in (self.low, self.high) else [self.low,
                                                                                   self.high]

    def keys(self):
        return [self.key] + self.also

    def overrides(self, value):
        text = yaml_value(self.decode(value))
        return [f"{k}={text}" for k in self.keys()]


class Sweep:
    """The checked sweep file."""

    def __init__(self, path, tree):
        self.path = path
        where = "sweep"
        if not isinstance(tree, dict) or set(tree) != {"sweep"}:
            extra = [k for k in (tree or {}) if k != "sweep"] if isinstance(tree, dict) else []
            if extra:
                raise SweepError(f"{path}: unknown top-level key '{extra[0]}'"
                                 + near(str(extra[0]), ["sweep"]))
            raise SweepError(f"{path}: expected one top-level map `sweep:`")
        s = tree["sweep"]
        if not isinstance(s, dict):
            raise SweepError(f"{path}: sweep: expected a map")
        for k in s:
            if k not in TOP_KEYS:
                raise SweepError(f"{path}: {where}.{k}: unknown key" + near(str(k), TOP_KEYS))
        for k in ("name", "base", "space", "trials"):
            if s.get(k) is None:
                raise SweepError(f"{path}: {where}.{k}: missing")
        get = lambda k: s.get(k, TOP_KEYS[k])  # noqa: E731
        self.name = get("name")
        if not isinstance(self.name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*",
                                                              self.name):
            raise SweepError(f"{path}: sweep.name: expected letters, digits, '.', '_' or '-', "
                             f"got {self.name!r}")
        base = get("base")
        if not isinstance(base, str) or not os.path.isfile(base):
            raise SweepError(f"{path}: sweep.base: no such train config file: {base}")
        self.base = os.path.abspath(base)

        ov = get("overrides")
        if isinstance(ov, dict):
            self.overrides = [f"{k}={yaml_value(v)}" for k, v in ov.items()]
        elif isinstance(ov, list) and all(isinstance(o, str) and "=" in o for o in ov):
            self.overrides = list(ov)
        else:
            raise SweepError(f"{path}: sweep.overrides: expected a map of train config keys")

        space = get("space")
        if not isinstance(space, dict) or not space:
            raise SweepError(f"{path}: sweep.space: expected a map of train config keys")
        self.params = [Param(str(k), v, f"{path}: sweep.space.{k}") for k, v in space.items()]

        self.seeds = self._int(s, "seeds", 1, 99)
        self.trials = self._int(s, "trials", 1, 10**6)
        self.lease_seconds = self._int(s, "lease_seconds", 5, 86400)
        self.seed_keys = get("seed_keys")
        if not isinstance(self.seed_keys, list) or not all(isinstance(k, str)
                                                           for k in self.seed_keys):
            raise SweepError(f"{path}: sweep.seed_keys: expected a list of train config keys")

        sampler = get("sampler")
        sampler = {"type": sampler} if isinstance(sampler, str) else sampler
        self.sampler = self._section(s, "sampler", SAMPLER_KEYS, sampler)
        if self.sampler["type"] not in ("grid", "random", "tpe"):
            raise SweepError(f"{path}: sweep.sampler: '{self.sampler['type']}' is not one of: "
                             "grid, random, tpe" + near(str(self.sampler["type"]),
                                                        ["grid", "random", "tpe"]))
        for k in ("seed", "startup_trials"):
            v = self.sampler[k]
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
                raise SweepError(f"{path}: sweep.sampler.{k}: expected an integer >= 0")

        b = self._section(s, "trial_budget", BUDGET_KEYS)
        for k in b:
            if isinstance(b[k], bool) or not isinstance(b[k], (int, float)) or b[k] < 0:
                raise SweepError(f"{path}: sweep.trial_budget.{k}: expected a number >= 0")
        if not b["steps"] and not b["minutes"]:
            raise SweepError(f"{path}: sweep.trial_budget: set steps or minutes (or both)")
        self.budget_steps, self.budget_minutes = int(b["steps"]), float(b["minutes"])

        o = self._section(s, "objective", OBJECTIVE_KEYS)
        if o["metric"] not in METRICS:
            raise SweepError(f"{path}: sweep.objective.metric: '{o['metric']}' is not one of: "
                             + ", ".join(METRICS) + near(str(o["metric"]), METRICS))
        if o["reduce"] not in ("best", "last", "mean_last_k"):
            raise SweepError(f"{path}: sweep.objective.reduce: '{o['reduce']}' is not one of: "
                             "best, last, mean_last_k")
        if o["direction"] not in ("maximize", "minimize"):
            raise SweepError(f"{path}: sweep.objective.direction: '{o['direction']}' is not "
                             "one of: maximize, minimize")
        if isinstance(o["k"], bool) or not isinstance(o["k"], int) or o["k"] < 1:
            raise SweepError(f"{path}: sweep.objective.k: expected an integer >= 1")
        if "k" in (s.get("objective") or {}) and o["reduce"] != "mean_last_k":
            raise SweepError(f"{path}: sweep.objective.k: only with reduce: mean_last_k")
        self.objective = o

        p = self._section(s, "pruner", PRUNER_KEYS)
        if p["type"] not in ("none", "median"):
            raise SweepError(f"{path}: sweep.pruner.type: '{p['type']}' is not one of: none, "
                             "median")
        for k in ("warmup_steps", "startup_trials"):
            if isinstance(p[k], bool) or not isinstance(p[k], int) or p[k] < 0:
                raise SweepError(f"{path}: sweep.pruner.{k}: expected an integer >= 0")
        self.pruner = p

        self.storage = get("storage")
        if not isinstance(self.storage, str):
            raise SweepError(f"{path}: sweep.storage: expected a database URL (or \"\")")

        keys = [k for prm in self.params for k in prm.keys()]
        for k in keys:
            if keys.count(k) > 1:
                raise SweepError(f"{path}: sweep.space.{k}: set by two parameters")
            if k in THREAD_KEYS:
                raise SweepError(f"{path}: sweep.space.{k}: the sweep sets the threads of each "
                                 "trial (--threads, --workers)")
            if k in self.seed_keys:
                raise SweepError(f"{path}: sweep.space.{k}: the sweep derives it from the trial "
                                 "number and seed index (sweep.seed_keys)")
        for o_ in self.overrides:
            k = o_.split("=", 1)[0]
            if k in keys:
                raise SweepError(f"{path}: sweep.overrides.{k}: also in sweep.space")

        self.enqueue = get("enqueue")
        if not isinstance(self.enqueue, list) or not all(isinstance(e, dict)
                                                         for e in self.enqueue):
            raise SweepError(f"{path}: sweep.enqueue: expected a list of maps key: value")
        by_key = {prm.key: prm for prm in self.params}
        for i, e in enumerate(self.enqueue):
            for k in e:
                if k not in by_key:
                    raise SweepError(f"{path}: sweep.enqueue[{i}].{k}: not in sweep.space"
                                     + near(str(k), by_key))
        self.grid_size = None
        if self.sampler["type"] == "grid":
            self.grid_size = 1
            for prm in self.params:
                self.grid_size *= len(prm.grid())

    def _int(self, s, key, lo, hi):
        v = s.get(key, TOP_KEYS[key])
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise SweepError(f"{self.path}: sweep.{key}: expected an integer from {lo} to {hi}, "
                             f"got {v!r}")
        return v

    def _section(self, s, key, known, value=None):
        value = s.get(key, {}) if value is None else value
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise SweepError(f"{self.path}: sweep.{key}: expected a map")
        for k in value:
            if k not in known:
                raise SweepError(f"{self.path}: sweep.{key}.{k}: unknown key" + near(str(k),
                                                                                   known))
        return {**known, **value}

    def param(self, key):
        for p in self.params:
            if p.key == key:
                return p
        return None

    def total(self):
        """The study's total: sweep.trials, or the grid's size when that is smaller."""
        return min(self.trials, self.grid_size) if self.grid_size else self.trials

    def description(self):
        """The space as stored with the study, to refuse a different sweep under the same name."""
        return {p.key: {"type": p.type, "low": getattr(p, "low", None),
                        "high": getattr(p, "high", None), "log": p.log, "step": p.step,
                        "choices": p.encoded, "also": p.also} for p in self.params}


def load(path, cli_overrides):
    """Reads the sweep file; `sweep.<key>=value` arguments set its own keys (YAML values), the
    other key=value arguments are train config overrides added to sweep.overrides."""
    if not os.path.isfile(path):
        raise SweepError(f"{path}: no such sweep file")
    try:
        with open(path) as f:
            tree = yaml.safe_load(f)
    except yaml.YAMLError as e:
        raise SweepError(f"{path}: invalid YAML: {str(e).splitlines()[0]}") from None
    train_overrides = []
    for a in cli_overrides:
        key, value = a.split("=", 1)
        if not key:
            raise SweepError(f"'{a}': expected key=value")
        if key.startswith("sweep."):
            try:
                v = yaml.safe_load(value) if value != "" else ""
            except yaml.YAMLError:
                raise SweepError(f"{a}: the value is not valid YAML") from None
            node = tree.setdefault("sweep", {}) if isinstance(tree, dict) else None
            if node is None:
                raise SweepError(f"{path}: expected one top-level map `sweep:`")
            parts = key.split(".")[1:]
            for p in parts[:-1]:
                if not isinstance(node.get(p), dict):
                    node[p] = {} if node.get(p) is None else node[p]
                    if not isinstance(node[p], dict):
                        node[p] = {"type": node[p]} if p == "sampler" else {}
                node = node[p]
            node[parts[-1]] = v
        else:
            train_overrides.append(a)
    sweep = Sweep(path, tree)
    sweep.overrides += train_overrides
    return sweep


# ---- Checking the space against the train config ------------------------------------------------

def print_config(socnav, base, overrides):
    """`socnav train base overrides --print-config`: (resolved config as a dict, None) or
    (None, socnav's error message)."""
    r = subprocess.run([socnav, "train", base, *overrides, "--print-config"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       stdin=subprocess.DEVNULL)
    if r.returncode != 0:
        msg = r.stderr.strip().splitlines()
        msg = msg[-1] if msg else f"exit status {r.returncode}"
        return None, re.sub(r"^socnav: error: ", "", msg)
    return yaml.safe_load(r.stdout), None


def leaf_keys(tree, prefix=""):
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(leaf_keys(v, prefix + k + "."))
        else:
            out[prefix + k] = v
    return out


def check_with_socnav(sweep, socnav):
    """Every key of the space is a train config key, and every probe value is one socnav takes:
    one message naming the key otherwise. The probe rounds run side by side; only when one fails
    do more calls find which key it was. Returns the resolved config of the first round."""
    rounds = max(len(p.probes()) for p in sweep.params)
    sets = [{p.key: p.probes()[i % len(p.probes())] for p in sweep.params} for i in range(rounds)]

    def probe_overrides(probe, params):
        return [o for p in params for o in p.overrides(p.encode(probe[p.key]))]

    def call(probe):
        return print_config(socnav, sweep.base, sweep.overrides + sweep_seed_overrides(sweep)
                            + probe_overrides(probe, sweep.params))

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, min(4, os.cpu_count() or 1))
                                               ) as pool:
        results = list(pool.map(call, sets))
    failed = [(probe, err) for probe, (_, err) in zip(sets, results) if err]
    if failed:
        resolved, err = print_config(socnav, sweep.base, sweep.overrides)
        if err:
            raise SweepError(f"{sweep.path}: sweep.base/overrides: {err}")
        keys = leaf_keys(resolved)
        for p in sweep.params:
            for k in p.keys():
                if k not in keys:
                    raise SweepError(f"{p.where}: '{k}' is not a train config key"
                                     + near(k, keys))
        for k in sweep.seed_keys:
            if k not in keys:
                raise SweepError(f"{sweep.path}: sweep.seed_keys: '{k}' is not a train config "
                                 "key" + near(k, keys))
        probe, err = failed[0]
        for p in sweep.params:  # which parameter: each alone at its probe value
            _, alone = print_config(socnav, sweep.base,
                                    sweep.overrides + probe_overrides(probe, [p]))
            if alone:
                raise SweepError(f"{p.where}: value {yaml_value(probe[p.key])}: {alone}")
        raise SweepError(f"{sweep.path}: sweep.space: the values "
                         + ", ".join(f"{k}={yaml_value(v)}" for k, v in probe.items())
                         + f" together: {err}")
    resolved = results[0][0]
    if sweep.objective["metric"].startswith("validation_") and \
            not leaf_keys(resolved).get("validation.interval_steps"):
        raise SweepError(f"{sweep.path}: sweep.objective.metric: "
                         f"{sweep.objective['metric']} needs validation.interval_steps above 0")
    return resolved


def sweep_seed_overrides(sweep):
    return [f"{k}=0" for k in sweep.seed_keys]
