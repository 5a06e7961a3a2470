"""LocalSettings' flat keys for the built-in methods' own settings (``method: pmke`` with
``horizon: 4``) have one source, the methods' settings classes: each flat key reaches the
method's settings, fails with the method field's own reason, and left unset gives the method's
default; every field of a built-in method's settings has its flat key."""

from __future__ import annotations

import dataclasses

import pytest

from ikopt.planners.local import LocalSettings
from ikopt.planners.local_methods import LOCAL_METHODS
from ikopt.settings import SettingsError

BUILT_IN = ("lsv", "lmke", "lse", "pmke", "pmci", "pmke_global")
#: a valid value other than every built-in default, and a bad one, for each method field
VALUES = {
    "horizon": (7, 0), "prediction_step": (0.07, 0.0), "update_interval": (0.03, -1.0),
    "tracking_weight": (123.0, 0.0), "prediction_iterations": (5, 0),
    "min_prediction_step": (0.001, 0.0), "start_candidates": (64, 0), "start_solves": (3, 0),
    "warm_start_projection": (2, -1), "hard_tracking": (True, None), "freeze": (True, None),
    "ki_coefficients": ((1.0, 2.0), None), "ki_file": (None, None),
}  # fmt: skip


def _method_fields():
    return [(m, f) for m in BUILT_IN
            for f in dataclasses.fields(LOCAL_METHODS[m].settings_class)]  # fmt: skip


def test_every_method_field_has_its_flat_key():
    """Every field of a built-in method's settings is a key of LocalSettings too."""
    flat = {f.name for f in dataclasses.fields(LocalSettings)}
    missing = sorted({f.name for _, f in _method_fields()} - flat)
    assert not missing, missing
    assert {f.name for _, f in _method_fields()} <= set(VALUES)


@pytest.mark.parametrize("method", BUILT_IN)
def test_unset_flat_keys_give_the_method_defaults(method):
    """LocalSettings(method=m) builds m's settings class with its own defaults."""
    cls = LOCAL_METHODS[method].settings_class
    assert LocalSettings(method=method).method_settings == cls()


@pytest.mark.parametrize(("method", "name"), [(m, f.name) for m, f in _method_fields()])
def test_a_flat_key_reaches_the_method(method, name):
    """A flat key set to a valid value is the method settings' value of that field."""
    good = VALUES[name][0]
    if good is None:
        pytest.skip("no value to set (a path, checked by the YAML adapter)")
    settings = LocalSettings(method=method, **{name: good})
    assert getattr(settings.method_settings, name) == good


@pytest.mark.parametrize(("method", "name"), [(m, f.name) for m, f in _method_fields()])
def test_a_bad_flat_key_fails_with_the_method_fields_reason(method, name):
    """A bad flat value fails naming the flat key and the value, with the reason the method's
    own settings class gives for the same value."""
    bad = VALUES[name][1]
    if bad is None:
        pytest.skip("no check on this field")
    cls = LOCAL_METHODS[method].settings_class
    with pytest.raises(SettingsError) as own:
        cls(**{name: bad})
    with pytest.raises(SettingsError) as flat:
        LocalSettings(method=method, **{name: bad})
    assert (flat.value.key, flat.value.value) == (name, bad)
    assert flat.value.reason == own.value.reason and own.value.reason


def test_a_flat_key_of_another_method_names_who_takes_it():
    """start_candidates on pmke fails: only for pmke_global (the unchanged message)."""
    with pytest.raises(SettingsError) as err:
        LocalSettings(method="pmke", start_candidates=64)
    assert err.value.reason == "only for pmke_global (not pmke)"
    with pytest.raises(SettingsError) as err:
        LocalSettings(method="lsv", horizon=3)
    assert err.value.reason == "only for the predictive methods (not lsv)"
