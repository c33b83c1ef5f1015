"""The generated pages of the docs site (mkdocs-gen-files runs this at every ``mkdocs build``).

Everything here is read from the code, so a new env id, CLI command or module gets its page with
no hand edit:

* ``envs/``: a page per id the package registers with Gymnasium (``ENV_SPECS`` and the other spec
  tables of ``monorail_env.envs``), in Gymnasium's env-page form: the class docstring's sections,
  the id's kwargs against the defaults (``EnvSettings``' meanings), its spaces as the env builds
  them, its reward settings; a vector-only id gets the page of its vector env; and the per-car view;
* ``cli/``: a page per command of ``monorail_env.cli.COMMANDS``, with the help its own parser prints;
* ``api/``: a page per public module (mkdocstrings renders it);
* ``changelog.md``: CHANGELOG.md.

The spaces come from the env class constructed with the id's kwargs: the constructor builds the
MuJoCo model and the spaces but never resets or steps, so a page costs 0.1-0.3 s (the first one
also loads, or once per machine compiles, the force kernel).

The page functions return Markdown and write nothing; only ``main()`` (run by mkdocs-gen-files)
writes, so ``tests/test_docs.py`` can call them directly.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import inspect
import io
import os
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = "monorail_env"
#: The class docstring's sections, in Gymnasium's env-page order.
SECTIONS = ("Description", "Action Space", "Observation Space", "Rewards", "Starting State", "Episode End",
            "Arguments", "Version History")
#: Which settings shape each reward term (the docstring's Rewards section says how); every term of
#: ``monorail_train.REWARD_TERMS`` must be here, so a new term fails the build until it is described.
REWARD_SETTINGS: dict[str, tuple[str, ...]] = {
    "reward_comfort_vertical": ("comfort_weight_vertical", "comfort_baseline"),
    "reward_comfort_lateral": ("comfort_weight_lateral", "comfort_baseline"),
    "reward_d2": ("d2_weight", "d2_threshold", "d2_excess_weight", "d2_excess_power"),
    "reward_energy": ("energy_weight",),
    "reward_termination": ("termination_penalty", "terminate_on_liftoff"),
}
#: Width (characters) the CLI help is wrapped at, whatever the terminal of the build.
HELP_COLUMNS = 100


# ------------------------------------------------------------------ helpers


def _value(value: Any) -> str:
    """A kwarg value as Python writes it, in a Markdown table cell."""
    return "`" + repr(value).replace("'", '"').replace("|", "\\|") + "`"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def docstring_sections(doc: str) -> dict[str, str]:
    """The ``## Name`` sections of a docstring (the text before the first one under ``""``)."""
    sections: dict[str, str] = {}
    name = ""
    lines: list[str] = []
    for line in inspect.cleandoc(doc).splitlines():
        m = re.match(r"^## (.+?)\s*$", line)
        if m:
            sections[name] = "\n".join(lines).strip()
            name, lines = m.group(1), []
        else:
            lines.append(line)
    sections[name] = "\n".join(lines).strip()
    return sections


@dataclasses.dataclass(frozen=True)
class Registered:
    """One id this package registers with Gymnasium."""

    env_id: str
    kwargs: dict[str, Any]
    env_class: type | None  # the entry point's class; None: a vector-only id (its entry point refuses gym.make)
    entry_point: str
    vector_entry_point: str | None


def registered_envs() -> dict[str, Registered]:
    """Every id whose entry point is in this package, from Gymnasium's registry (read at call time, in
    registration order): whatever spec table an id comes from, it gets a page."""
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator, registry

    import monorail_env  # noqa: F401  (registers the ids)

    out = {}
    for env_id, spec in registry.items():
        ep = spec.entry_point
        if not (isinstance(ep, str) and ep.startswith(PACKAGE + ".")):
            continue
        creator = load_env_creator(ep)
        cls = creator if inspect.isclass(creator) and issubclass(creator, gym.Env) else None
        vep = spec.vector_entry_point if isinstance(spec.vector_entry_point, str) else None
        out[env_id] = Registered(env_id, dict(spec.kwargs), cls, ep, vep)
    return out


def class_sections(cls: type) -> tuple[dict[str, str], type]:
    """The env-page sections of ``cls``'s runtime docstring (``MonorailTrainEnv``'s has its kwarg
    table filled in), or, for a subclass whose docstring has none, those of the nearest base class
    that has them (returned with it). No class with every section is an error: the pages never
    silently lose one."""
    for base in cls.__mro__:
        sections = docstring_sections(base.__dict__.get("__doc__") or "")
        if all(name in sections for name in SECTIONS):
            return sections, base
    raise RuntimeError(f"no class in {cls.__name__}'s MRO has a docstring with the sections {SECTIONS}")


def env_page_path(env_id: str) -> str:
    return f"envs/{env_id}.md"


@dataclasses.dataclass(frozen=True)
class EnvFacts:
    """What a page reports of one id, read from the env as constructed (never reset or stepped)."""

    action_space: str
    observation_space: str
    n_cars: int
    action_names: tuple[str, ...] = ()
    observation_blocks: tuple[tuple[str, int, int, str, str], ...] = ()  # name, start, stop, first, last label
    per_car_action_space: str | None = None  # None where the per-car view refuses the id (or has none)
    per_car_observation_space: str | None = None
    train_class: type | None = None  # a vector-only id's: the class of the trains its sub-envs are cars of


def env_facts(reg: Registered) -> EnvFacts:
    """The spaces and names of the id's env and of its per-car view. A vector-only id is built with
    ``gym.make_vec(id, num_envs=n_cars)`` (one train's worth of sub-envs) and reports a sub-env's spaces."""
    from monorail_env.envs.per_car import MonorailPerCarEnv

    if reg.env_class is None:
        import gymnasium as gym

        from monorail_env.envs.settings import EnvSettings

        n_cars = reg.kwargs.get("n_cars", EnvSettings.n_cars)
        vec = gym.make_vec(f"{PACKAGE}:{reg.env_id}", num_envs=n_cars)
        try:
            trains = getattr(vec.unwrapped, "trains", None)
            return EnvFacts(str(vec.single_action_space), str(vec.single_observation_space), n_cars,
                            train_class=type(trains[0]) if trains else None)
        finally:
            vec.close()
    env = reg.env_class(**reg.kwargs)
    try:
        names = env.observation_names
        blocks = tuple((name, s.start, s.stop, names[s.start], names[s.stop - 1])
                       for name, s in env.observation_structure.items())
        per_car: tuple[str | None, str | None]
        try:
            view = MonorailPerCarEnv(env)
            agent = view.possible_agents[0]
            per_car = (str(view.action_space(agent)), str(view.observation_space(agent)))
        except ValueError:
            per_car = (None, None)
        return EnvFacts(str(env.action_space), str(env.observation_space), env.simulator.scenario.n_cars,
                        tuple(env.action_names), blocks, per_car[0], per_car[1])
    finally:
        env.close()


# ------------------------------------------------------------------ env pages


def _kwargs_table(reg: Registered, train_class: type | None = None) -> str:
    """The id's kwargs against the defaults: the class's signature (a vector-only id's: its trains'
    class), else ``EnvSettings`` (whose meanings every table uses)."""
    from monorail_env.envs.settings import EnvSettings

    fields = {f.name: f for f in dataclasses.fields(EnvSettings)}
    defaults = {name: f.default for name, f in fields.items()}
    cls = reg.env_class if reg.env_class is not None else train_class
    if cls is not None:
        params = inspect.signature(cls).parameters.values()
        defaults.update({p.name: p.default for p in params if p.default is not inspect.Parameter.empty})
    unknown = sorted(set(reg.kwargs) - set(defaults))
    if unknown:
        raise RuntimeError(f"{reg.env_id}: kwargs {unknown} are neither EnvSettings fields nor defaults of its class")
    if not reg.kwargs:
        return "None: every kwarg has its class default."
    rows = ["| kwarg | this id | default | meaning |", "|---|---|---|---|"]
    for name, value in reg.kwargs.items():
        meaning = fields[name].metadata["meaning"] if name in fields else "(see the class)"
        rows.append(f"| `{name}` | {_value(value)} | {_value(defaults[name])} | {_cell(meaning)} |")
    return "\n".join(rows) + "\n\nEvery other kwarg has its default."


def _reward_table(kwargs: Mapping[str, Any]) -> str:
    from monorail_env.envs.monorail_train import REWARD_TERMS
    from monorail_env.envs.settings import FIELD_NAMES, EnvSettings

    if set(REWARD_TERMS) != set(REWARD_SETTINGS):
        raise RuntimeError(f"monorail_train.REWARD_TERMS {REWARD_TERMS} and gen_pages.REWARD_SETTINGS "
                           f"{tuple(REWARD_SETTINGS)} differ: describe the new term's settings here")
    settings = EnvSettings(**{k: v for k, v in kwargs.items() if k in FIELD_NAMES})
    rows = ["| term (in `info`) | its settings in this id |", "|---|---|"]
    for term in REWARD_TERMS:
        values = ", ".join(f"`{name}={getattr(settings, name)!r}`".replace("'", '"') for name in REWARD_SETTINGS[term])
        rows.append(f"| `{term}` | {values} |")
    return "\n".join(rows)


def _qualname(obj: Any) -> str:
    return f"{obj.__module__}.{obj.__qualname__}"


def env_page(env_id: str, facts: EnvFacts | None = None) -> str:
    """The page of one registered id (``facts`` from ``env_facts`` when not given)."""
    envs = registered_envs()
    if env_id not in envs:
        raise KeyError(f"{env_id!r} is not a registered id of this package ({', '.join(envs)})")
    reg = envs[env_id]
    facts = facts or env_facts(reg)
    if reg.env_class is None:
        return vector_env_page(reg, facts)
    cls = reg.env_class
    sec, source = class_sections(cls)
    description = sec["Description"]
    if source is not cls:
        own = inspect.cleandoc(cls.__doc__ or "")
        module_doc = inspect.cleandoc(inspect.getmodule(cls).__doc__ or "")
        description = (f"{own}\n\n{module_doc}\n\nThe sections below are those of `{_qualname(source)}`, which "
                       f"`{cls.__name__}` extends; the tables (spaces, kwargs, reward settings) are this id's own.")
    actions = "\n".join(f"| {i} | `{name}` |" for i, name in enumerate(facts.action_names))
    blocks = "\n".join(f"| `{name}` | {start}:{stop} | {stop - start} | `{first}` ... `{last}` |"
                       for name, start, stop, first, last in facts.observation_blocks)
    return f"""# {env_id}

| | |
|---|---|
| Action Space | `{facts.action_space}` |
| Observation Space | `{facts.observation_space}` |
| import | `gymnasium.make("monorail_env:{env_id}")` |
| cars | {facts.n_cars} |
| class | `{_qualname(cls)}` |

Generated from the code: the id's kwargs from Gymnasium's registry (`monorail_env.envs`), the spaces
from the class constructed with them, the sections from the class docstring (shared by the ids of
the class; what is particular to this id is in the tables).

## Description

{description}

## Kwargs of this id

{_kwargs_table(reg)}

## Action Space

`{facts.action_space}`, one entry per controlled damper:

| index | damper |
|---|---|
{actions}

{sec["Action Space"]}

## Observation Space

`{facts.observation_space}`, in these blocks (`observation_structure`; every element is named in
`observation_names`):

| block | slice | size | names |
|---|---|---|---|
{blocks}

{sec["Observation Space"]}

## Rewards

{_reward_table(reg.kwargs)}

{sec["Rewards"]}

## Starting State

{sec["Starting State"]}

## Episode End

{sec["Episode End"]}

## Arguments

{sec["Arguments"]}

## Version History

{sec["Version History"]}
"""


def vector_env_page(reg: Registered, facts: EnvFacts) -> str:
    """The page of a vector-only id: ``gym.make`` refuses it, ``gym.make_vec`` builds it."""
    from gymnasium.envs.registration import load_env_creator

    maker = load_env_creator(reg.vector_entry_point) if reg.vector_entry_point else None
    module_doc = inspect.cleandoc(inspect.getmodule(maker).__doc__ or "") if maker else ""
    return f"""# {reg.env_id}

| | |
|---|---|
| Action Space (one sub-env) | `{facts.action_space}` |
| Observation Space (one sub-env) | `{facts.observation_space}` |
| import | `gymnasium.make_vec("monorail_env:{reg.env_id}", num_envs=N)` (a vector env only) |
| cars | {facts.n_cars} per train |
| vector entry point | `{reg.vector_entry_point}` |

Generated from the code: the id's kwargs from Gymnasium's registry, a sub-env's spaces from
`gymnasium.make_vec` with `num_envs` = {facts.n_cars}, the description from the vector entry
point's module.

## Description

{module_doc}

## Kwargs of this id

{_kwargs_table(reg, facts.train_class)}

## Rewards

Each sub-env's reward terms are the base env's restricted to what it controls (see the
description); the settings that shape them:

{_reward_table(reg.kwargs)}
"""


def envs_index(envs: Mapping[str, Registered], facts: Mapping[str, EnvFacts]) -> str:
    """The Environments landing page: every id with its spaces."""
    from monorail_env.envs.monorail_train import MonorailTrainEnv

    summary = docstring_sections(MonorailTrainEnv.__doc__ or "")[""]
    rows = []
    for i, f in facts.items():
        reg = envs[i]
        kind = f"`{reg.env_class.__name__}`" if reg.env_class is not None else "vector only"
        rows.append(f"| [{i}]({i}.md) | {kind} | {f.n_cars} | `{f.action_space}` | `{f.observation_space}` | "
                    f"{', '.join(sorted(reg.kwargs)) or 'class defaults'} |")
    table = "\n".join(rows)
    return f"""# Environments

{summary}

`import monorail_env` registers these ids with Gymnasium (`monorail_env.envs`); each page is
generated from the code. A vector-only id's spaces are those of one sub-env.

| id | class | cars | action space | observation space | kwargs set |
|---|---|---|---|---|---|
{table}

The [per-car view](per_car.md) makes every car of a train an agent.
"""


def per_car_page(envs: Mapping[str, Registered], facts: Mapping[str, EnvFacts]) -> str:
    """The per-car (one agent per car) view: its module docstring and its spaces for every id."""
    from monorail_env.envs import per_car

    rows = "\n".join(f"| [{i}]({i}.md) | {f.n_cars} | `{f.per_car_action_space}` | `{f.per_car_observation_space}` |"
                     for i, f in facts.items() if f.per_car_action_space is not None)
    vector = ", ".join(f"[{i}]({i}.md)" for i, reg in envs.items() if reg.env_class is None)
    vector_line = f"\n\nVector-only ids whose sub-envs are cars: {vector}." if vector else ""
    return f"""# Per-car view

`monorail_env.envs.per_car.MonorailPerCarEnv` (a PettingZoo `ParallelEnv`, extra `[marl]`) and
`PerCarVecEnv` (an SB3 `VecEnv`, no extra) wrap an env of any id whose cars control the same
dampers.{vector_line}

{inspect.cleandoc(per_car.__doc__ or "")}

```python
from monorail_env.envs.per_car import MonorailPerCarEnv

env = MonorailPerCarEnv("MonorailTrain-v1")  # agents car0 (head) ... car3 (tail)
observations, infos = env.reset(seed=0)
```

Every agent's spaces, per id (agents `car0` ... `car{{n-1}}`; the observation ends with the two flags
{", ".join(f"`{f}`" for f in per_car.POSITION_FLAGS)}):

| id | agents | action space | observation space |
|---|---|---|---|
{rows}
"""


# ------------------------------------------------------------------ CLI pages


def commands() -> dict[str, tuple[str, str]]:
    from monorail_env import cli

    return dict(cli.COMMANDS)


def command_help(name: str) -> str:
    """What ``monorail <name> --help`` prints, from the command's own parser: its ``main(["--help"])``
    exits through argparse before doing anything else."""
    module_name = commands()[name][0]
    module = importlib.import_module(module_name)
    out = io.StringIO()
    saved = {k: os.environ.get(k) for k in ("COLUMNS", "NO_COLOR", "PYTHON_COLORS")}
    os.environ.update(COLUMNS=str(HELP_COLUMNS), NO_COLOR="1", PYTHON_COLORS="0")
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            try:
                code = module.main(["--help"])
            except SystemExit as exc:
                code = exc.code
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    text = out.getvalue()
    if code not in (0, None) or not text.startswith("usage:"):
        raise RuntimeError(f"{module_name}.main(['--help']) gave exit code {code!r} and no usage text")
    return text.rstrip()


def cli_page(name: str) -> str:
    module_name, line = commands()[name]
    module = importlib.import_module(module_name)
    doc = inspect.cleandoc(module.__doc__ or "")
    rest = doc.split("\n\n", 1)[1].strip("\n") if "\n\n" in doc else ""  # an indented first line is code
    api = "api/" + module_name.replace(".", "/") + ".md"
    return f"""# monorail {name}

{line[0].upper() + line[1:]}.

```text
{command_help(name)}
```

{rest}

Module: [`{module_name}`](../{api}) (its `main(argv)`).
"""


def cli_index() -> str:
    rows = "\n".join(f"| [`monorail {n}`]({n}.md) | {_cell(line)} |" for n, (_, line) in commands().items())
    return f"""# Command line

`monorail <command> [options]`; `monorail --help` lists the commands, `monorail <command> --help` a
command's options (the pages below are that help, generated from each command's parser).

| command | what it does |
|---|---|
{rows}
"""


# ------------------------------------------------------------------ API pages


def public_modules() -> list[str]:
    """Dotted names of the package's public modules (no part starting with ``_`` but ``__init__``),
    found on disk (nothing is imported)."""
    base = ROOT / PACKAGE
    names = []
    for path in sorted(base.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if any(p.startswith("_") for p in parts) or "__pycache__" in path.parts:
            continue
        names.append(".".join(parts))
    return sorted(names)


def api_page_path(module: str) -> str:
    return "api/" + module.replace(".", "/") + ".md"


def api_page(module: str) -> str:
    return f"# `{module}`\n\n::: {module}\n"


def api_summary(modules: list[str]) -> str:
    """The literate-nav of api/: the package's page first, then each subpackage as a section holding
    its own page and its modules."""
    packages = {m.rsplit(".", 1)[0] for m in modules if "." in m}
    lines = []
    for m in modules:
        link = api_page_path(m)[len("api/"):]
        if m == PACKAGE:
            lines.append(f"* [{m}]({link})")
            continue
        indent = "    " * (m.count(".") - 1)
        if m in packages:
            lines.append(f"{indent}* {m}")
            lines.append(f"{indent}    * [{m}]({link})")
        else:
            lines.append(f"{indent}* [{m.rsplit('.', 1)[-1]}]({link})")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ the build


Page = tuple[str, str, str | None]  # path under docs/, Markdown, the source file a reader would edit


def env_pages() -> Iterator[Page]:
    """The Environments section: its overview, a page per registered id, the per-car view, its nav."""
    envs = registered_envs()
    facts = {env_id: env_facts(reg) for env_id, reg in envs.items()}
    yield "envs/index.md", envs_index(envs, facts), None
    for env_id in envs:
        yield env_page_path(env_id), env_page(env_id, facts[env_id]), "monorail_env/envs/__init__.py"
    yield "envs/per_car.md", per_car_page(envs, facts), "monorail_env/envs/per_car.py"
    nav = "".join(f"* [{env_id}]({env_id}.md)\n" for env_id in envs)
    yield "envs/SUMMARY.md", f"* [Overview](index.md)\n{nav}* [Per-car view](per_car.md)\n", None


def cli_pages() -> Iterator[Page]:
    yield "cli/index.md", cli_index(), "monorail_env/cli.py"
    for name, (module_name, _) in commands().items():
        yield f"cli/{name}.md", cli_page(name), module_name.replace(".", "/") + ".py"
    nav = "".join(f"* [{name}]({name}.md)\n" for name in commands())
    yield "cli/SUMMARY.md", f"* [Overview](index.md)\n{nav}", None


def api_pages() -> Iterator[Page]:
    modules = public_modules()
    for m in modules:
        yield api_page_path(m), api_page(m), None
    yield "api/SUMMARY.md", api_summary(modules), None


def pages() -> Iterator[Page]:
    """Every generated page."""
    yield from env_pages()
    yield from cli_pages()
    yield from api_pages()
    yield "changelog.md", changelog_page(), "CHANGELOG.md"


def relink_from_root(text: str) -> str:
    """Markdown written at the repository root (README, CHANGELOG) with its relative links made
    relative to docs/: ``docs/x.md`` becomes ``x.md``, any other path goes up out of docs/
    (``../monorail_env/...``); URLs, anchors and absolute paths are left alone."""

    def relink(m: re.Match[str]) -> str:
        target = m.group(2)
        if re.match(r"^[a-z][a-z0-9+.-]*:|^#|^/", target):
            return m.group(0)
        target = target[len("docs/"):] if target.startswith("docs/") else "../" + target
        return f"{m.group(1)}({target})"

    return re.sub(r"(\])\(([^)\s]+)\)", relink, text)


def changelog_page() -> str:
    return relink_from_root((ROOT / "CHANGELOG.md").read_text(encoding="utf-8"))


def main() -> None:
    import mkdocs_gen_files

    for path, text, source in pages():
        with mkdocs_gen_files.open(path, "w") as fh:
            fh.write(text)
        if source is not None:
            mkdocs_gen_files.set_edit_path(path, Path("..") / source)


if __name__ in ("__main__", "<run_path>"):  # mkdocs-gen-files runs it with runpy.run_path
    main()
