"""The parameter table, config/params.yaml and the msg_defs, kept in sync (no DDS)."""
import re
from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter

from robust_equilibrium_ros import available_methods
from robust_equilibrium_ros.ros import cdr, params
from robust_equilibrium_ros.ros.engine import Status

ROOT = Path(__file__).resolve().parents[1]


def file_parameters() -> dict:
    return yaml.safe_load((ROOT / "config" / "params.yaml").read_text())[
        "robust_equilibrium"]["ros__parameters"]


def test_params_yaml_has_every_parameter_with_its_default_and_a_comment():
    values = file_parameters()
    assert set(values) == {spec.name for spec in params.SPECS}
    text = (ROOT / "config" / "params.yaml").read_text()
    for spec in params.SPECS:
        assert values[spec.name] == spec.default, spec.name
        assert type(values[spec.name]) is type(spec.default), spec.name  # 54.0, not 54
        before = text.split(f"\n    {spec.name}:")[0].rstrip().splitlines()[-1]
        assert before.strip().startswith("#"), f"{spec.name} has no comment"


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
        descriptor = spec.descriptor()
        assert descriptor.description
        if spec.low is not None:
            ranges = descriptor.integer_range or descriptor.floating_point_range
            assert ranges and ranges[0].from_value == spec.low
    assert params.SPEC_BY_NAME["qos_depth"].descriptor().read_only


@pytest.mark.parametrize("name, value", [
    ("method", "magic"), ("friction_coefficient", 0.0), ("friction_coefficient", -1.0),
    ("mass", 0.0), ("gravity", 0.0), ("generators_per_contact", 2),
    ("generators_per_contact", 65), ("cone_linearization", "diagonal"),
    ("force_error_bound", -1.0), ("max_batch_size", 0), ("cache_size", 0),
    ("executor", "threads"),
])
def test_bad_values_refused_with_a_reason(name, value):
    result = params.validate([Parameter(name, value=value)])
    assert not result.successful and name in result.reason


@pytest.mark.parametrize("name, value", [("method", m) for m in available_methods()] + [
    ("friction_coefficient", 1e-3), ("force_error_bound", 0.0), ("frame_id", ""),
    ("generators_per_contact", 3), ("cone_linearization", "outer"), ("use_sim_time", True)])
def test_good_values_accepted(name, value):
    assert params.validate([Parameter(name, value=value)]).successful


def test_model_parameters_are_all_in_the_cache_key():
    config = params.NodeConfig()
    for name, changed in (("method", "pp"), ("generators_per_contact", 4),
                          ("force_error_bound", 1.0), ("cone_linearization", "outer")):
        assert config.replace({name: changed}).model_settings.key() != \
            config.model_settings.key(), name
    # friction, mass and gravity enter through the stance (ContactSet.key)
    assert {"friction_coefficient", "mass", "gravity"} <= params.MODEL_PARAMETERS


def test_msg_defs_document_every_status_code_and_field():
    text = (ROOT / "msg_defs" / "EquilibriumResult.msg").read_text()
    for status in Status:
        assert re.search(rf"uint8 STATUS_{status.name}\s*=\s*{status.value}\b", text), status
    for name, _, _, _ in cdr.RESULT_FIELDS:
        assert name in text
    for stem in ("Contacts", "Query", "SupportPolygon"):
        assert (ROOT / "msg_defs" / f"{stem}.msg").read_text().strip()
