"""The parameter table, config/params.yaml and the msg_defs, kept in sync (no DDS)."""
import dataclasses
import inspect
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from rclpy.parameter import Parameter

from robust_equilibrium_ros import ContactSet, available_methods, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.methods import METHODS
from robust_equilibrium_ros.ros.params import ModelSettings
from robust_equilibrium_ros.ros import cdr, params
from robust_equilibrium_ros.ros.param_descriptors import descriptor, validate
from robust_equilibrium_ros.ros.engine import Status

ROOT = Path(__file__).resolve().parents[1]


def file_parameters() -> dict:
    return yaml.safe_load((ROOT / "config" / "params.yaml").read_text())[
        "/**"]["ros__parameters"]


def test_params_file_is_keyed_for_any_node_name_and_namespace():
    assert list(yaml.safe_load((ROOT / "config" / "params.yaml").read_text())) == ["/**"]


def test_params_yaml_has_every_parameter_with_its_default_and_a_comment():
    values = file_parameters()
    assert set(values) == {spec.name for spec in params.SPECS}
    text = (ROOT / "config" / "params.yaml").read_text()
    for spec in params.SPECS:
        assert values[spec.name] == spec.default, spec.name
        assert type(values[spec.name]) is type(spec.default), spec.name  # 54.0, not 54
        before = text.split(f"\n    {spec.name}:")[0].rstrip().splitlines()[-1]
        assert before.strip().startswith("#"), f"{spec.name} has no comment"


def comment_above(name: str) -> str:
    """The comment lines right above ``name:`` in config/params.yaml, joined."""
    lines = (ROOT / "config" / "params.yaml").read_text().split(f"\n    {name}:")[0]
    comment = []
    for line in reversed(lines.splitlines()):
        if not line.strip().startswith("#"):
            break
        comment.append(line.strip().lstrip("#").strip())
    return " ".join(reversed(comment))


NUMBER = r"(-?\d+(?:\.\d+)?(?:e-?\d+)?)"


def written_range(comment: str) -> tuple[float, float]:
    """(low, high) as params.yaml writes it: "a..b", or "> 0 and <= b" (low = TINY, the
    smallest value a descriptor's inclusive range can give for "> 0")."""
    interval = re.search(NUMBER + r"\.\." + NUMBER, comment)
    if interval:
        return float(interval[1]), float(interval[2])
    positive = re.search(r"> 0 and <= " + NUMBER, comment)
    assert positive, f"no range written in {comment!r}"
    return params.TINY, float(positive[1])


@pytest.mark.parametrize("spec", [spec for spec in params.SPECS if spec.low is not None],
                         ids=lambda spec: spec.name)
def test_params_yaml_writes_the_range_the_node_enforces(spec):
    assert written_range(comment_above(spec.name)) == (spec.low, spec.high)


@pytest.mark.parametrize("spec", [spec for spec in params.SPECS if spec.choices],
                         ids=lambda spec: spec.name)
def test_params_yaml_names_every_accepted_choice(spec):
    words = set(re.findall(r"[a-z_]+", comment_above(spec.name)))
    assert set(spec.allowed()) <= words, set(spec.allowed()) - words


def test_a_range_written_wrong_is_caught():
    # the parser above must tell a wrong range from the right one, in both spellings
    assert written_range("Robot mass m [kg], > 0 and <= 1e5.") == (params.TINY, 1e5)
    assert written_range("Generators, 3..64 (8 = default).") == (3.0, 64.0)
    assert written_range("depth, 1..1e5.") != (1.0, 1e6)


def test_node_config_defaults_match_the_table():
    config = params.NodeConfig()
    for spec in params.SPECS:
        assert getattr(config, spec.name) == spec.default


def test_contract_parameters_exist():
    names = {spec.name for spec in params.SPECS}
    assert {"method", "friction_coefficient", "generators_per_contact", "mass",
            "force_error_bound", "gravity", "frame_id", "max_batch_size", "cache_size",
            "qos_depth"} <= names


def test_descriptors_carry_ranges_and_read_only():
    for spec in params.SPECS:
        shown = descriptor(spec)
        assert shown.description
        if spec.low is not None:
            ranges = shown.integer_range or shown.floating_point_range
            assert ranges and ranges[0].from_value == spec.low
    assert descriptor(params.SPEC_BY_NAME["qos_depth"]).read_only
    assert descriptor(params.SPEC_BY_NAME["method"]).additional_constraints == \
        "one of: " + ", ".join(available_methods())


@pytest.mark.parametrize("name", ["friction_coefficient", "mass", "gravity",
                                  "cone_tolerance"])
def test_descriptor_ranges_say_what_is_accepted(name):
    """A parameter that must be > 0 shows a positive lower bound, and both ends of the
    range shown are accepted (describe used to show 0.0, which was refused)."""
    shown = descriptor(params.SPEC_BY_NAME[name])
    low = shown.floating_point_range[0].from_value
    high = shown.floating_point_range[0].to_value
    assert 0.0 < low <= 1e-6
    for value in (low, high):
        assert validate([Parameter(name, value=value)], params.NodeConfig()).successful
    for value in (0.0, high * 1.01):
        assert not validate([Parameter(name, value=value)],
                                   params.NodeConfig()).successful


@pytest.mark.parametrize("name, value", [
    ("method", "magic"), ("friction_coefficient", 0.0), ("friction_coefficient", -1.0),
    ("mass", 0.0), ("gravity", 0.0), ("generators_per_contact", 2),
    ("generators_per_contact", 65), ("cone_linearization", "diagonal"),
    ("force_error_bound", -1.0), ("max_batch_size", 0), ("cache_size", 0),
    ("executor", "threads"), ("pp_projection", "qhull"), ("cone_tolerance", 0.0),
    ("cone_tolerance", -1e-3),
])
def test_bad_values_refused_with_a_reason(name, value):
    result = validate([Parameter(name, value=value)], params.NodeConfig())
    assert not result.successful and name in result.reason


@pytest.mark.parametrize("name, value", [("method", m) for m in available_methods()] + [
    ("friction_coefficient", 1e-3), ("force_error_bound", 0.0), ("frame_id", ""),
    ("generators_per_contact", 3), ("cone_linearization", "outer"),
    ("cone_linearization", "certified"), ("pp_projection", "cdd"), ("pp_projection", "trace"),
    ("cone_tolerance", 1e-4), ("markers", True), ("use_sim_time", True)])
def test_good_values_accepted(name, value):
    assert validate([Parameter(name, value=value)], params.NodeConfig()).successful


def test_contract_defaults_method_pp_trace_inner_one_millimetre():
    config = params.NodeConfig()
    assert (config.method, config.pp_projection, config.cone_linearization,
            config.cone_tolerance) == ("pp", "trace", "inner", 1e-3)


@pytest.mark.parametrize("current, change, words", [
    ({"force_error_bound": 5.0}, {"method": "qf"}, "qf"),
    ({"method": "qf"}, {"force_error_bound": 5.0}, "qf"),
    ({}, {"method": "qf", "force_error_bound": 0.5}, "qf"),
    ({"method": "ipr"}, {"cone_linearization": "certified"}, "certified"),
    ({"cone_linearization": "certified"}, {"method": "lp"}, "certified"),
])
def test_combinations_that_cannot_work_are_refused_in_either_order(current, change, words):
    base = dataclasses.replace(params.NodeConfig(), **current)
    result = validate([Parameter(n, value=v) for n, v in change.items()], base)
    assert not result.successful and words in result.reason


@pytest.mark.parametrize("current, change", [
    ({"force_error_bound": 5.0}, {"method": "qf", "force_error_bound": 0.0}),
    ({"method": "qf"}, {"method": "pp", "force_error_bound": 5.0}),
    ({}, {"method": "pp", "cone_linearization": "certified"}),
])
def test_combinations_set_together_can_leave_a_refused_pair(current, change):
    base = dataclasses.replace(params.NodeConfig(), **current)
    assert validate([Parameter(n, value=v) for n, v in change.items()],
                           base).successful


def test_node_config_is_made_from_the_table():
    assert [f.name for f in dataclasses.fields(params.NodeConfig)] == \
        [spec.name for spec in params.SPECS]
    assert not hasattr(params.NodeConfig, "replace")  # dataclasses.replace does it


def test_model_settings_come_from_the_table_with_the_documented_mapping():
    settings = {f.name for f in dataclasses.fields(ModelSettings)}
    assert {spec.setting for spec in params.SPECS if spec.setting} == settings
    config = dataclasses.replace(params.NodeConfig(), generators_per_contact=5,
                                 force_error_bound=2.5, cone_linearization="outer",
                                 pp_projection="cdd", cone_tolerance=0.02, method="ipr")
    assert config.model_settings == ModelSettings(
        method="ipr", generators=5, force_error_bound=2.5, linearization="outer",
        projection="cdd", tolerance=0.02)
    # the node's names -> the core's keywords, as build_model spells them
    assert config.model_settings.build_arguments() == {
        "method": "ipr", "generators": 5, "emax": 2.5, "linearization": "outer",
        "projection": "cdd", "tolerance": 0.02}
    keywords = set(inspect.signature(build_model).parameters) - {"stance"}
    assert set(params.BUILD_KEYWORDS.values()) == keywords
    for spec in params.SPECS:  # the module docstring's table is made from the table
        if spec.core:
            assert re.search(rf"^{spec.name}\s+\S.*{re.escape(spec.core)}$", params.__doc__,
                             re.M), spec.name


def changed_value(spec):
    """Another accepted value of ``spec``: the next choice, or the other end of its range."""
    allowed = spec.allowed()
    if allowed:
        return allowed[(allowed.index(spec.default) + 1) % len(allowed)]
    other = spec.high if spec.default != spec.high else spec.low
    return type(spec.default)(other)


@pytest.mark.parametrize("spec", params.MODEL_SPECS, ids=lambda spec: spec.name)
def test_every_model_setting_is_in_the_cache_key(spec):
    config = params.NodeConfig()
    assert spec.name in params.MODEL_PARAMETERS
    changed = dataclasses.replace(config, **{spec.name: changed_value(spec)})
    assert changed.model_settings.key() != config.model_settings.key()


def test_model_parameters_are_the_settings_and_the_stance():
    settings = {spec.name for spec in params.SPECS if spec.setting}
    stance = {spec.name for spec in params.SPECS if (spec.core or "").startswith("ContactSet(")}
    assert settings and stance
    # friction, mass and gravity enter through the stance (ContactSet.key), frame_id
    # decides whether the stance is accepted
    assert params.MODEL_PARAMETERS == settings | stance | {"frame_id"}
    assert {"friction_coefficient", "mass", "gravity"} == stance


def test_build_model_takes_the_settings_like_its_keywords():
    """build_model(stance, settings) builds what the keywords build (the cache's builder)."""
    points, normals, tangents = biped_stance(step_length=0.1)
    stance = ContactSet(points, normals, tangents=tangents)
    for settings in (ModelSettings(), ModelSettings(method="ipr", generators=5,
                                                    force_error_bound=20.0),
                     ModelSettings(projection="cdd", linearization="outer", generators=6),
                     ModelSettings(linearization="certified", tolerance=0.01)):
        model = build_model(stance, settings)
        twin = build_model(stance, settings.method, settings.generators,
                           settings.force_error_bound, settings.linearization,
                           projection=settings.projection, tolerance=settings.tolerance)
        assert (model.name, model.generators, model.emax, model.linearization) == (
            twin.name, twin.generators, twin.emax, twin.linearization)
        coms = np.random.default_rng(1).uniform(-0.3, 0.3, (40, 2))
        np.testing.assert_array_equal(model.check(coms).margin, twin.check(coms).margin)


def test_combinations_are_read_from_the_model_traits(monkeypatch):
    """check_config asks the model class (robust, linearizations), not a list of names:
    a method registered without a robust variant is refused with emax > 0."""
    class StaticOnly(METHODS["pp"]):
        name = "static_only"
        robust = False
        linearizations = ("inner",)
    monkeypatch.setitem(METHODS, "static_only", StaticOnly)
    base = dataclasses.replace(params.NodeConfig(), method="static_only")
    assert params.check_config(base) is None
    refused = params.check_config(dataclasses.replace(base, force_error_bound=1.0))
    assert refused and "static_only" in refused and "robust" in refused
    refused = params.check_config(dataclasses.replace(base, cone_linearization="outer"))
    assert refused and "outer" in refused and "static_only" in refused


def readme_parameter_table() -> dict[str, str]:
    """name -> default cell of the README's table under '### Parameters'."""
    text = (ROOT / "README.md").read_text()
    section = text.split("\n### Parameters\n", 1)[1].split("\n### ", 1)[0]
    return {match[1]: match[2].strip() for match in
            re.finditer(r"^\| `(\w+)` \| ([^|]*) \|", section, re.M)}


def test_readme_parameter_table_has_every_parameter_with_its_default():
    table = readme_parameter_table()
    assert list(table) == [spec.name for spec in params.SPECS]
    for spec in params.SPECS:
        cell = table[spec.name]
        if isinstance(spec.default, bool):
            assert cell == str(spec.default).lower(), spec.name
        elif isinstance(spec.default, str):
            assert cell == f"`{spec.default}`", spec.name
        else:
            assert float(cell) == spec.default, spec.name


def test_msg_defs_document_every_status_code_and_field():
    text = (ROOT / "msg_defs" / "EquilibriumResult.msg").read_text()
    for status in Status:
        assert re.search(rf"uint8 STATUS_{status.name}\s*=\s*{status.value}\b", text), status
    for name, _, _, _ in cdr.RESULT_FIELDS:
        assert name in text
    for stem in ("Contacts", "Query", "SupportPolygon"):
        assert (ROOT / "msg_defs" / f"{stem}.msg").read_text().strip()
