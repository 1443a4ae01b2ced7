"""What a sweep writes in its folder (trials.csv, summary.md, best.yaml, the pictures) and what
`--status` prints, all from the study's storage: every sweep process on every machine writes the
same files from the same study. Each file is written under a temporary name and renamed."""

import csv
import io
import math
import os
import statistics
import warnings

import yaml

import spec as spec_mod
from trials import write_atomic

STATES = {"COMPLETE": "complete", "PRUNED": "pruned", "FAIL": "failed", "RUNNING": "running",
          "WAITING": "waiting"}


def fmt(v, digits=4):
    if v is None:
        return ""
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return f"{v:.{digits}g}"
    return str(v)


class Row:
    """A trial as the reports see it."""

    def __init__(self, t, sweep, live):
        self.number = t.number
        self.state = STATES.get(t.state.name, t.state.name.lower())
        self.params = {}
        for p in sweep.params:
            if p.key in t.params:
                self.params[p.key] = p.decode(t.params[p.key])
        self.runs = live.get(t.number) or t.user_attrs.get("runs") or []
        objs = [r["objective"] for r in self.runs if r.get("objective") is not None]
        self.objective = statistics.fmean(objs) if objs else None
        if self.state == "complete" and t.value is not None:
            self.objective = t.value
        self.spread = statistics.stdev(objs) if len(objs) > 1 else None
        self.n = len(objs)
        self.env_steps = sum(int(r.get("env_steps") or 0) for r in self.runs)
        self.minutes = sum(float(r.get("minutes") or 0) for r in self.runs)
        self.lease = t.user_attrs.get("lease")
        self.error = t.user_attrs.get("error")


def rows(study, sweep, live):
    return [Row(t, sweep, live) for t in study.get_trials(deepcopy=False)
            if t.state.name != "WAITING"]


def ranked(rs, direction):
    sign = -1 if direction == "maximize" else 1
    order = {"complete": 0, "pruned": 1, "running": 2, "failed": 3}
    return sorted(rs, key=lambda r: (order.get(r.state, 4),
                                     sign * r.objective if r.objective is not None else math.inf,
                                     r.number))


def trials_csv(rs, sweep):
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["number", "seed", "state", "objective", "env_steps", "minutes", "folder"]
               + [f"params.{p.key}" for p in sweep.params])
    for r in sorted(rs, key=lambda r: r.number):
        runs = r.runs or [{"seed": i} for i in range(sweep.seeds)]
        for run in runs:
            w.writerow([r.number, run.get("seed", ""), r.state, fmt(run.get("objective"), 6),
                        run.get("env_steps", 0), fmt(run.get("minutes", 0.0), 4),
                        run.get("folder", "")]
                       + [spec_mod.yaml_value(r.params[p.key]) if p.key in r.params else ""
                          for p in sweep.params])
    return out.getvalue()


def importances(study):
    """fANOVA importances (Optuna's default evaluator, which needs scikit-learn), or why not."""
    try:
        import optuna
        complete = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"]
        if len(complete) < 2:
            return None, "fewer than 2 complete trials"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return optuna.importance.get_param_importances(
                study, evaluator=optuna.importance.FanovaImportanceEvaluator(seed=0)), None
    except Exception as e:  # Optuna refuses a space it cannot model (one value only, ...)
        return None, str(e).splitlines()[0] if str(e) else type(e).__name__


def best_row(rs, direction):
    done = [r for r in rs if r.state == "complete" and r.objective is not None]
    return ranked(done, direction)[0] if done else None


def summary_md(rs, sweep, study, url_masked, command, out_dir, eval_hint):
    o = sweep.objective
    counts = {s: sum(1 for r in rs if r.state == s) for s in
              ("complete", "pruned", "failed", "running")}
    lines = [f"# Sweep `{sweep.name}`", "",
             "Made by:", "", "```", command, "```", "",
             f"- study `{sweep.name}` in `{url_masked}`; base `{sweep.base}`",
             f"- sampler {sweep.sampler['type']}, pruner {sweep.pruner['type']}"
             + (f" (median of the finished trials at the same env step after "
                f"{sweep.pruner['warmup_steps']} steps, from {sweep.pruner['startup_trials']} "
                "finished trials on)" if sweep.pruner["type"] == "median" else ""),
             f"- objective: {o['direction']} {o['metric']} ({o['reduce']}"
             + (f", k={o['k']}" if o["reduce"] == "mean_last_k" else "")
             + f" over each run's validations), the mean over {sweep.seeds} seed(s)",
             f"- budget per run: {sweep.budget_steps or '-'} env steps, "
             f"{sweep.budget_minutes or '-'} minutes",
             f"- trials: {len(rs)} of {sweep.total()}: " + ", ".join(f"{v} {k}" for k, v in
                                                                     counts.items()), ""]
    if sweep.overrides:
        lines += ["Fixed overrides: `" + " ".join(sweep.overrides) + "`", ""]
    lines += ["## Trials, best first", "",
              "| rank | trial | state | objective | spread (sd) | seeds | env steps | minutes | "
              + " | ".join(p.key for p in sweep.params) + " |",
              "|" + "---|" * (8 + len(sweep.params))]
    for i, r in enumerate(ranked(rs, o["direction"]), 1):
        lines.append(f"| {i} | {r.number} | {r.state} | {fmt(r.objective)} | {fmt(r.spread)} | "
                     f"{r.n} | {r.env_steps} | {r.minutes:.1f} | "
                     + " | ".join(spec_mod.yaml_value(r.params[p.key]) if p.key in r.params
                                  else "" for p in sweep.params) + " |")
    lines.append("")
    b = best_row(rs, o["direction"])
    if b:
        lines += ["## Best trial", "",
                  f"Trial {b.number}: {o['metric']} {fmt(b.objective)}"
                  + (f" (sd {fmt(b.spread)} over {b.n} seeds)" if b.n > 1 else "") + ", "
                  + ", ".join(f"{k}={spec_mod.yaml_value(v)}" for k, v in b.params.items())
                  + ". Its full config is `best.yaml`:", "", "```bash",
                  f"socnav train {os.path.join(out_dir, 'best.yaml')} --out runs/{sweep.name}-best",
                  eval_hint(b), "```", ""]
    imp, why = importances(study) if study is not None else (None, "computed at the end of "
                                                              "the sweep")
    lines += ["## Parameter importances (fANOVA)", ""]
    if imp:
        lines += ["| parameter | importance |", "|---|---|"]
        lines += [f"| {k} | {v:.3f} |" for k, v in imp.items()]
    else:
        lines.append(f"Not computable: {why}.")
    lines += ["", "## Pictures", "", "![objective against trial number](objective_vs_trial.png)",
              "", "![objective against each parameter](objective_vs_params.png)", ""]
    failed = [r for r in rs if r.state == "failed" and r.error]
    if failed:
        lines += ["## Failed trials", ""] + [f"- trial {r.number}: {r.error}" for r in failed]
        lines.append("")
    return "\n".join(lines)


def plots(rs, sweep, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    o = sweep.objective
    shown = [r for r in rs if r.objective is not None and r.state in ("complete", "pruned")]
    # Objective against trial number, with the best so far.
    fig, ax = plt.subplots(figsize=(6.4, 4))
    for state, marker, colour in (("complete", "o", "tab:blue"), ("pruned", "x", "tab:grey")):
        pts = [(r.number, r.objective) for r in shown if r.state == state]
        if pts:
            ax.scatter(*zip(*pts), marker=marker, color=colour, label=state)
    best, xs, ys = None, [], []
    for r in sorted((r for r in shown if r.state == "complete"), key=lambda r: r.number):
        if best is None or (r.objective > best if o["direction"] == "maximize"
                            else r.objective < best):
            best = r.objective
        xs.append(r.number)
        ys.append(best)
    if xs:
        ax.step(xs, ys, where="post", color="tab:orange", label="best so far")
    ax.set_xlabel("trial")
    ax.set_ylabel(o["metric"])
    ax.set_title(f"{sweep.name}: {o['metric']} by trial")
    ax.grid(alpha=0.3)
    if shown:
        ax.legend()
    save(fig, os.path.join(out_dir, "objective_vs_trial.png"))
    plt.close(fig)
    # Objective against each parameter.
    n = len(sweep.params)
    cols = min(n, 3)
    nrows = (n + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.4 * nrows), squeeze=False)
    for i, p in enumerate(sweep.params):
        ax = axes[i // cols][i % cols]
        for state, marker, colour in (("complete", "o", "tab:blue"), ("pruned", "x", "tab:grey")):
            pts = [(r.params[p.key], r.objective) for r in shown
                   if r.state == state and p.key in r.params]
            if not pts:
                continue
            if p.type == "categorical":
                labels = [spec_mod.yaml_value(c) for c in p.choices]
                pts = [(labels.index(spec_mod.yaml_value(x)), y) for x, y in pts]
            ax.scatter(*zip(*pts), marker=marker, color=colour, label=state)
        if p.type == "categorical":
            ax.set_xticks(range(len(p.choices)))
            ax.set_xticklabels([spec_mod.yaml_value(c) for c in p.choices], fontsize=8)
        elif p.log:
            ax.set_xscale("log")
        ax.set_xlabel(p.key)
        ax.set_ylabel(o["metric"])
        ax.grid(alpha=0.3)
    for j in range(n, nrows * cols):
        axes[j // cols][j % cols].axis("off")
    fig.suptitle(f"{sweep.name}: {o['metric']} against each parameter")
    fig.tight_layout()
    save(fig, os.path.join(out_dir, "objective_vs_params.png"))
    plt.close(fig)


def save(fig, path):
    tmp = f"{path}.tmp.{os.getpid()}"
    fig.savefig(tmp, format="png", dpi=100)
    os.replace(tmp, path)


def best_yaml(config, row, sweep, header):
    """The best trial's resolved config: what its seed-0 run trained with, with the trial's
    budget, and the thread counts given back to the machine that trains it (0: derived)."""
    c = config
    c.setdefault("train", {})
    c["train"]["name"] = f"{sweep.name}-best"
    c["train"]["threads"] = 0
    c["train"]["budget_steps"] = sweep.budget_steps
    c["train"]["budget_minutes"] = sweep.budget_minutes
    c.setdefault("env", {})["threads"] = 0
    c.setdefault("learner", {})["torch_threads"] = 0
    text = yaml.safe_dump(c, sort_keys=False, default_flow_style=None, width=100)
    return "".join(f"# {h}\n" for h in header) + text


def status_table(rs, sweep, total):
    head = ["trial", "state", *[p.key for p in sweep.params], "objective", "env steps",
            "minutes", "worker"]
    body = []
    for r in sorted(rs, key=lambda r: r.number):
        from store import describe_lease
        body.append([str(r.number), r.state,
                     *[spec_mod.yaml_value(r.params[p.key]) if p.key in r.params else ""
                       for p in sweep.params],
                     fmt(r.objective), str(r.env_steps), f"{r.minutes:.1f}",
                     describe_lease(r.lease) if r.state == "running" else ""])
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()  # noqa
    out = [line(head)] + [line(b) for b in body]
    counts = {s: sum(1 for r in rs if r.state == s) for s in
              ("complete", "pruned", "failed", "running")}
    out.append(f"{len(rs)} of {total} trials: " + ", ".join(f"{v} {k}" for k, v in
                                                          counts.items()))
    return "\n".join(out) + "\n"
