"""The docs site's generated pages (docs/_scripts/gen_pages.py) and its link rule (docs/_scripts/hooks.py).

The page functions are called directly: no MkDocs build (CI builds the site with --strict).
"""

from __future__ import annotations

import importlib.util
import logging
import sys
from pathlib import Path
from types import ModuleType

import pytest
from gymnasium.envs.registration import registry

from monorail_env import cli, envs

SCRIPTS = Path(__file__).resolve().parents[1] / "docs" / "_scripts"


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"docs_{name}", SCRIPTS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def gen() -> ModuleType:
    return _load("gen_pages")


def _expected_shapes(kwargs: dict) -> tuple[int, int]:
    """Action and observation sizes from the class docstring's description, counted by hand: per
    bogie (two a car) a lateral and two vertical dampers; per car 6 floor accelerations (3 points,
    vertical and lateral) and 3 angular ones; each controlled damper's velocity and stroke, the
    previous action, 6 floor velocity estimates and 3 rates per car where observed."""
    n_cars = kwargs.get("n_cars", 4)
    per_bogie = {"all": 3, "lateral": 1, "vertical": 2}[kwargs.get("controlled_dampers", "all")]
    n_act = 2 * n_cars * per_bogie
    n_obs = 9 * n_cars
    n_obs += 2 * n_act if kwargs.get("observe_damper_state") else 0
    n_obs += n_act if kwargs.get("observe_previous_action") else 0
    n_obs += 6 * n_cars if kwargs.get("observe_velocity_estimate") else 0
    n_obs += 3 * n_cars if kwargs.get("observe_angular_velocity") else 0
    return n_act, n_obs


def _registered_ids() -> list[str]:
    return [i for i, spec in registry.items() if isinstance(spec.entry_point, str)
            and spec.entry_point.startswith("monorail_env.")]


def test_every_registered_id_gets_its_page_with_its_kwargs_and_spaces(gen):
    pages = {path: text for path, text, _ in gen.env_pages()}
    ids = _registered_ids()
    assert set(envs.ENV_SPECS) <= set(ids) and set(envs.PER_CAR_ENV_SPECS) <= set(ids)
    assert set(envs.PER_CAR_LINE_ENV_SPECS) <= set(ids)
    for env_id in ids:
        text = pages[f"envs/{env_id}.md"]
        assert text.startswith(f"# {env_id}\n")
        for name, value in registry[env_id].kwargs.items():  # the id's kwargs, each with its value, in the table
            assert f"| `{name}` | `{value!r}`".replace("'", '"') in text, (env_id, name)
        assert f"[{env_id}]({env_id}.md)" in pages["envs/SUMMARY.md"]
        assert f"[{env_id}]({env_id}.md)" in pages["envs/index.md"]
    for env_id, kwargs in envs.ENV_SPECS.items():
        text = pages[f"envs/{env_id}.md"]
        assert f'gymnasium.make("monorail_env:{env_id}")' in text
        n_act, n_obs = _expected_shapes(kwargs)
        assert f"| Action Space | `Box(-1.0, 1.0, ({n_act},), float32)` |" in text
        assert f"| Observation Space | `Box(-inf, inf, ({n_obs},), float32)` |" in text
        for section in gen.SECTIONS:
            assert f"\n## {section}\n" in text, (env_id, section)
    for env_id, kwargs in envs.PER_CAR_ENV_SPECS.items():  # a sub-env is one car: its dampers and channels
        text = pages[f"envs/{env_id}.md"]
        n_act, n_obs = _expected_shapes(kwargs)
        n_cars = kwargs.get("n_cars", 4)
        assert f'gymnasium.make_vec("monorail_env:{env_id}", num_envs=N)' in text
        assert f"| Action Space (one sub-env) | `Box(-1.0, 1.0, ({n_act // n_cars},), float32)` |" in text
        assert f"| Observation Space (one sub-env) | `Box(-inf, inf, ({n_obs // n_cars + 2},), float32)` |" in text
    for env_id in envs.PER_CAR_LINE_ENV_SPECS:  # the line's cars: a vector env only, its page says so
        assert f'gymnasium.make_vec("monorail_env:{env_id}", num_envs=N)' in pages[f"envs/{env_id}.md"]


def _register(monkeypatch, env_id: str, kwargs: dict) -> None:
    """``env_id`` added as a developer adds one (ENV_SPECS, then register_envs); undone after the test."""
    monkeypatch.setitem(envs.ENV_SPECS, env_id, kwargs)
    monkeypatch.setitem(registry, env_id, None)  # so that teardown removes it
    del registry[env_id]
    envs.register_envs()


def test_a_new_id_gets_its_page_with_no_hand_edit(gen, monkeypatch):
    _register(monkeypatch, "MonorailDocsTest-v9", {"n_cars": 2, "controlled_dampers": "lateral"})
    pages = {path: text for path, text, _ in gen.env_pages()}
    text = pages["envs/MonorailDocsTest-v9.md"]
    assert "| Action Space | `Box(-1.0, 1.0, (4,), float32)` |" in text
    assert "| Observation Space | `Box(-inf, inf, (18,), float32)` |" in text
    assert '| `n_cars` | `2` | `4` |' in text
    assert "| 3 | `car1_rear_bogie_lateral_damper` |" in text
    assert "[MonorailDocsTest-v9](MonorailDocsTest-v9.md)" in pages["envs/SUMMARY.md"]


def test_an_id_with_an_unknown_kwarg_is_refused(gen, monkeypatch):
    _register(monkeypatch, "MonorailDocsTest-v9", {"n_car": 2})
    with pytest.raises(TypeError, match="n_car"):
        gen.env_page("MonorailDocsTest-v9")


def test_every_cli_command_gets_the_help_of_its_own_parser(gen, monkeypatch):
    for name in cli.COMMANDS:
        text = gen.command_help(name)
        assert text.startswith(f"usage: monorail {name} "), name
        assert "-h, --help" in text
    # the page does not depend on the terminal of the build
    monkeypatch.setenv("COLUMNS", "40")
    narrow = gen.command_help("train")
    monkeypatch.setenv("COLUMNS", "240")
    wide = gen.command_help("train")
    monkeypatch.delenv("COLUMNS")
    assert narrow == wide == gen.command_help("train")


def test_every_public_module_gets_an_api_page(gen):
    modules = gen.public_modules()
    assert "monorail_env.envs.monorail_train" in modules and "monorail_env" in modules
    assert not [m for m in modules if any(part.startswith("_") for part in m.split("."))]
    pages = {path: text for path, text, _ in gen.api_pages()}
    loader = "monorail_env.config.loader"
    assert pages["api/monorail_env/config/loader.md"] == f"# `{loader}`\n\n::: {loader}\n"
    assert "    * [loader](monorail_env/config/loader.md)" in pages["api/SUMMARY.md"].splitlines()


def _pages_warning(url: str, src: str = "learning.md") -> logging.LogRecord:
    msg = (f"Doc file '{src}' contains a link '{url}', but the target '{url}' is not found among "
           "documentation files.")
    return logging.LogRecord("mkdocs.structure.pages", logging.WARNING, __file__, 0, msg, None, None)


def test_only_links_that_leave_docs_for_an_existing_repo_file_are_lowered():
    hooks = _load("hooks")
    docs = SCRIPTS.parent
    f = hooks._OutsideLinks(docs)
    kept = _pages_warning("../monorail_env/cli.py")
    assert f.filter(kept) and kept.levelno == logging.INFO
    from_howto = _pages_warning("../../CHANGELOG.md#changelog", src="howto/x.md")
    assert f.filter(from_howto) and from_howto.levelno == logging.INFO
    for broken in (_pages_warning("../monorail_env/no_such_module.py"), _pages_warning("no_such_page.md")):
        assert f.filter(broken) and broken.levelno == logging.WARNING, broken.getMessage()


def test_root_markdown_links_are_made_relative_to_docs(gen):
    text = "[l](docs/learning.md#a), [c](monorail_env/cli.py), [u](https://x.org/a), [a](#x), ![i](docs/figures/p.png)"
    assert gen.relink_from_root(text) == ("[l](learning.md#a), [c](../monorail_env/cli.py), [u](https://x.org/a), "
                                          "[a](#x), ![i](figures/p.png)")
