"""Pressure map and the model parameter file."""

from conftest import CONFIG
import numpy as np
import pytest
from tetrabot_ros.model.params import load_params, ModelParams, names, ParamError, read_mapping
from tetrabot_ros.model.pressure import (lengths_from_pressure, limit_pressure,
                                         pressure_from_lengths, PressureMap, unlimited_pressure)
import yaml


def test_pressure_map_and_limits():
    assert pressure_from_lengths(0.0) == 0.5
    assert pressure_from_lengths(0.01) == pytest.approx(1.3)
    assert np.array_equal(pressure_from_lengths([-0.01, 0.05]), [0.0, 3.0])
    assert pressure_from_lengths(0.01, gain=100, offset=0.2, p_max=1.0) == 1.0
    assert lengths_from_pressure(1.3) == pytest.approx(0.01)


def test_pressure_map_is_one_equation_and_one_limit():
    l = np.array([-0.01, 0.0, 0.01, 0.05])  # noqa: E741
    assert np.allclose(unlimited_pressure(l), [-0.3, 0.5, 1.3, 4.5])
    assert np.array_equal(limit_pressure(unlimited_pressure(l)), pressure_from_lengths(l))
    assert np.array_equal(PressureMap(load_params(pressure_map='linear'))(l),
                          pressure_from_lengths(l))
    assert np.array_equal(limit_pressure(np.array([-1.0, 2.0, 5.0]), 0.5, 2.5), [0.5, 2.0, 2.5])


def test_pressure_map_counts_saturations():
    pm = PressureMap(load_params(pressure_map='linear'))
    p = pm(np.array([-0.01, 0.0, 0.01, 0.04]))
    assert np.allclose(p, [0.0, 0.5, 1.3, 3.0])
    assert pm.last_saturated == 2 and pm.saturations == 2
    pm(np.zeros(3))
    assert pm.last_saturated == 0 and pm.saturations == 2


def test_config_file_is_a_ros_params_file_with_every_parameter():
    data = yaml.safe_load((CONFIG / 'tetrabot.yaml').read_text())
    assert set(data['/**']['ros__parameters']) == set(names())
    p = load_params(CONFIG / 'tetrabot.yaml')
    assert (p.limb_length, p.muscle_radius, p.gait_period_ticks, p.rho_max) == (
        0.24, 0.013, 100.0, 0.12)
    assert p.period == pytest.approx(1.0)


def test_default_path_finds_the_file_and_overrides_apply():
    assert load_params() == load_params(CONFIG / 'tetrabot.yaml')
    assert load_params(deadzone=0.02).deadzone == 0.02
    with pytest.raises(ParamError, match='unknown'):
        load_params(dead_zone=0.02)


@pytest.mark.parametrize('change, message', [
    ({'limb_length': -1.0}, "'limb_length' must be > 0"),
    ({'tick': 'fast'}, "'tick' must be a finite number"),
    ({'rho_max': 0.5}, 'beyond the limb'),
    ({'pressure_min_bar': 3.0}, 'pressure_min_bar must be below'),
    ({'deadzone': 0.2}, 'deadzone'),
    ({'max_step_bar': float('nan')}, 'finite'),
])
def test_bad_values_fail_with_a_message_that_says_what_to_fix(change, message):
    with pytest.raises(ParamError, match=message):
        load_params(**change)


def test_bad_files_fail_clearly(tmp_path):
    missing = tmp_path / 'missing.yaml'
    with pytest.raises(ParamError, match='cannot read'):
        load_params(missing)
    broken = tmp_path / 'broken.yaml'
    broken.write_text('/**: {ros__parameters: {limb_length: [}')
    with pytest.raises(ParamError, match='cannot read'):
        load_params(broken)
    partial = tmp_path / 'partial.yaml'
    partial.write_text('limb_length: 0.3\n')
    with pytest.raises(ParamError, match='missing parameter'):
        load_params(partial)
    flat = tmp_path / 'flat.yaml'
    flat.write_text(yaml.safe_dump(read_mapping(CONFIG / 'tetrabot.yaml')))
    assert load_params(flat) == load_params()
    assert isinstance(load_params(flat), ModelParams)


def test_unknown_keys_in_the_model_section_raise_naming_key_and_file(tmp_path):
    data = yaml.safe_load((CONFIG / 'tetrabot.yaml').read_text())
    data['/**']['ros__parameters']['dead_zone'] = 0.02
    data['/**']['ros__parameters']['use_sim_time'] = True      # ROS's own: allowed
    path = tmp_path / 'typo.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ParamError, match=f'{path}: unknown model parameter.* dead_zone'):
        load_params(path)


def test_node_sections_are_the_nodes_and_the_model_section_is_required(tmp_path):
    data = yaml.safe_load((CONFIG / 'tetrabot.yaml').read_text())
    data['/**/gait_generator'] = {'ros__parameters': {'rate_hz': 50.0, 'limb_length': 9.0}}
    both = tmp_path / 'both.yaml'
    both.write_text(yaml.safe_dump(data))
    assert load_params(both) == load_params()       # node sections are left to the nodes
    with pytest.raises(ParamError, match='no "/\\*\\*: ros__parameters" section'):
        load_params(CONFIG / 'driver.yaml')


def test_the_file_is_typed_as_the_nodes_read_it(tmp_path):
    # YAML 1.1 reads 1e-2 as a string; rcl (and so every node) as the double 0.01.
    text = (CONFIG / 'tetrabot.yaml').read_text().replace('tick: 0.01', 'tick: 1e-2')
    assert 'tick: 1e-2' in text
    path = tmp_path / 'exp.yaml'
    path.write_text(text)
    assert load_params(path).tick == 0.01
    path.write_text(text.replace('tick: 1e-2', "tick: '1e-2'"))
    with pytest.raises(ParamError, match="'tick' must be a finite number, got '1e-2'"):
        load_params(path)


# --- gait files -----------------------------------------------------------------------------
def test_a_gait_file_round_trips_and_loads_over_the_model_file(tmp_path):
    from tetrabot_ros.model.params import gait_names, read_gait_file, write_gait_file

    gait = load_params(gait_profile='shaped', shaped_beta=-2.718281828459045,
                       shaped_lead_s=1e-05, shaped_duty=0.6000000000000001,
                       shaped_tau_backward_ticks=333.3333333333333)
    path = tmp_path / 'gait.yaml'
    write_gait_file(path, gait, 'a header\nof two lines')
    assert path.read_text().startswith('# a header\n# of two lines\n/**:\n')
    values = read_gait_file(path)
    assert list(values) == list(gait_names()) and values['gait_profile'] == 'shaped'
    assert load_params(CONFIG / 'tetrabot.yaml', **values) == gait
    # the nodes read it as a params file after config/tetrabot.yaml: the same model section
    assert read_mapping(path) == values


def test_a_gait_file_holds_only_gait_parameters_and_values_in_range(tmp_path):
    from tetrabot_ros.model.params import read_gait_file

    path = tmp_path / 'gait.yaml'
    path.write_text('/**:\n  ros__parameters:\n    limb_length: 0.3\n')
    with pytest.raises(ParamError, match='not gait parameter'):
        read_gait_file(path)
    path.write_text('/**:\n  ros__parameters:\n    shaped_duty: 0.9\n')
    with pytest.raises(ParamError, match=r"'shaped_duty' must lie in \[0.3, 0.7\]"):
        load_params(**read_gait_file(path))
    with pytest.raises(ParamError, match='gait_profile'):
        load_params(gait_profile='wavy')


def test_an_older_model_file_without_the_gait_parameters_still_loads(tmp_path):
    from tetrabot_ros.model.params import gait_names, required_names

    values = read_mapping(CONFIG / 'tetrabot.yaml')
    old = tmp_path / 'old.yaml'
    old.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        n: values[n] for n in required_names()}}}))
    assert load_params(old) == load_params()
    assert not set(gait_names()) & set(required_names())
