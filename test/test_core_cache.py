"""The model cache: reuse, LRU eviction, and keys that never mix models."""
import numpy as np
import pytest

from robust_equilibrium_ros import ContactSet, available_methods, build_from_arrays, build_model
from robust_equilibrium_ros.cache import ModelCache
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros.params import ModelSettings  # plain data, no rclpy

FAST = "pp" if "pp" in available_methods() else available_methods()[0]


def stance(shift: float = 0.0, **kwargs) -> ContactSet:
    points, normals, tangents = biped_stance(step_length=shift)
    return ContactSet(points, normals, tangents=tangents, **kwargs)


def counting_builder():
    built = []

    def build(contact_set, settings):
        built.append(settings)
        return build_model(contact_set, method=settings.method,
                           generators=settings.generators, emax=settings.force_error_bound)
    return build, built


def test_same_content_reuses_the_same_model():
    build, built = counting_builder()
    cache = ModelCache(4, build)
    settings = ModelSettings(FAST)
    first, hit_first = cache.get(stance(), settings)
    again, hit_again = cache.get(stance(), settings)  # a new object, same content
    assert (hit_first, hit_again) == (False, True)
    assert again is first and len(built) == 1
    assert (cache.stats.hits, cache.stats.misses) == (1, 1)


@pytest.mark.parametrize("change", [
    {"settings": ModelSettings(FAST, generators=4)},
    {"settings": ModelSettings(FAST, force_error_bound=5.0)},
    {"settings": ModelSettings(FAST, linearization="outer")},
    {"stance": {"friction": 0.5}}, {"stance": {"mass": 60.0}}, {"stance": {"gravity": 9.0}},
    {"shift": 0.1},
])
def test_anything_that_changes_the_answer_changes_the_key(change):
    cache = ModelCache(8)
    base, _ = cache.get(stance(), ModelSettings(FAST))
    other, hit = cache.get(stance(change.get("shift", 0.0), **change.get("stance", {})),
                           change.get("settings", ModelSettings(FAST)))
    assert not hit and other is not base


def test_methods_have_distinct_entries():
    cache = ModelCache(8)
    models = {method: cache.get(stance(), ModelSettings(method))[0]
              for method in available_methods() if method != "lp"}
    assert len({id(model) for model in models.values()}) == len(models)


def test_lru_eviction_keeps_the_recent_ones():
    cache = ModelCache(2)
    settings = ModelSettings(FAST)
    a, _ = cache.get(stance(0.0), settings)
    cache.get(stance(0.1), settings)
    cache.get(stance(0.0), settings)          # a is now the most recent
    cache.get(stance(0.2), settings)          # evicts 0.1
    assert cache.get(stance(0.0), settings) == (a, True)
    assert not cache.get(stance(0.1), settings)[1]
    assert len(cache) == 2 and cache.stats.evictions == 2


def test_shrinking_capacity_evicts_and_bad_capacity_is_refused():
    cache = ModelCache(4)
    for shift in (0.0, 0.1, 0.2):
        cache.get(stance(shift), ModelSettings(FAST))
    cache.capacity = 1
    assert len(cache) == 1
    with pytest.raises(ValueError):
        cache.capacity = 0


def test_failed_build_caches_nothing():
    def failing(contact_set, settings):
        raise ValueError("method: nope")
    cache = ModelCache(2, failing)
    with pytest.raises(ValueError):
        cache.get(stance(), ModelSettings(FAST))
    assert len(cache) == 0


def test_cached_model_answers_like_a_fresh_one():
    cache = ModelCache(2)
    coms = np.random.default_rng(0).uniform(-0.3, 0.3, (50, 2))
    cached, _ = cache.get(stance(), ModelSettings(FAST))
    fresh = build_model(stance(), method=FAST)
    np.testing.assert_array_equal(cached.check(coms).equilibrium, fresh.check(coms).equilibrium)


def test_a_model_built_before_the_lookup_is_adopted_once():
    """adopt(): the model a caller built from raw arrays (build_from_arrays) is cached on a
    miss; on a hit the cached one answers and the new one is dropped, like get()."""
    cache = ModelCache(4)
    settings = ModelSettings(FAST)
    points, normals, tangents = biped_stance(step_length=0.0)
    first = build_from_arrays(points, normals, tangents=tangents)
    adopted, hit = cache.adopt(first, settings)
    assert (adopted, hit) == (first, False) and cache.stats.misses == 1
    again, hit = cache.adopt(build_from_arrays(points, normals, tangents=tangents), settings)
    assert again is first and hit
    assert cache.get(stance(), settings) == (first, True)  # the same key as get()'s
    other, hit = cache.adopt(build_from_arrays(points, normals, tangents=tangents,
                                               generators=4), ModelSettings(FAST, generators=4))
    assert other is not first and not hit and len(cache) == 2


def test_frames_keys_hold_every_parameter_and_never_meet_contact_set_keys():
    """frames_key (the node's key, from raw contact frames): each parameter that changes
    the answer, and each bit of the frames, changes it; it is never a ContactSet key."""
    points, normals, tangents = biped_stance(step_length=0.1)
    frames = np.concatenate((points, normals, tangents)).tobytes()

    def key(frames=frames, friction=0.3, mass=54.0, gravity=9.81, **settings):
        return ModelCache.frames_key(frames, ModelCache.stance_parameters(
            friction, mass, gravity, ModelSettings(FAST, **settings)))
    moved = bytearray(frames)
    moved[0] ^= 1                           # the lowest bit of the first point's x
    keys = [key(), key(friction=0.5), key(mass=60.0), key(gravity=9.0),
            key(generators=4), key(force_error_bound=5.0), key(linearization="outer"),
            key(frames=bytes(moved)), ModelCache.key(stance(0.1), ModelSettings(FAST))]
    assert len(set(keys)) == len(keys)
    assert key() == key(frames=bytes(frames))        # equal content, equal key


def test_fetch_builds_on_a_miss_only_and_caches_no_failure():
    cache = ModelCache(2)
    points, normals, tangents = biped_stance(step_length=0.0)
    built = []

    def build():
        built.append(1)
        return build_from_arrays(points, normals, tangents=tangents)
    key = ModelCache.frames_key(np.concatenate((points, normals, tangents)).tobytes(),
                                ModelCache.stance_parameters(0.3, 54.0, 9.81,
                                                             ModelSettings(FAST)))
    first, hit = cache.fetch(key, build)
    assert not hit and cache.fetch(key, build) == (first, True) and len(built) == 1
    assert (cache.stats.hits, cache.stats.misses) == (1, 1)

    def failing():
        raise ValueError("normals: nope")
    with pytest.raises(ValueError):
        cache.fetch(key[:1] + (0.9,) + key[2:], failing)
    assert len(cache) == 1
