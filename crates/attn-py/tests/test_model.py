"""Targets of attention from Python: fit_gmm, GaussianMixture, Tracker."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import attn

CENTRES = np.array([[2.0, -0.8, 1.0], [2.0, 0.0, 1.0], [2.0, 0.8, 1.0]])


def blobs(n=3000, seed=0):
    rng = np.random.default_rng(seed)
    pts = np.vstack([rng.normal(c, 0.05, (n, 3)) for c in CENTRES]).astype(np.float32)
    return pts


def sort_by_y(means):
    return means[np.argsort(means[:, 1])]


def test_bic_finds_three_blobs_and_their_means():
    pts = blobs()
    cloud = attn.PointCloud(pts)
    model = attn.fit_gmm(cloud, np.ones(len(pts), np.float32), k_range=(1, 6))
    assert model.k == 3
    np.testing.assert_allclose(sort_by_y(model.means), CENTRES, atol=0.01)
    np.testing.assert_allclose(model.weights.sum(), 1.0, rtol=1e-9)
    assert model.covariances.shape == (3, 3, 3)
    np.testing.assert_allclose(model.covariances, np.transpose(model.covariances, (0, 2, 1)))
    hist = model.log_likelihood_history
    assert all(b >= a - 1e-9 for a, b in zip(hist, hist[1:])), "EM log-likelihood decreased"
    assert min(model.bic_by_k, key=lambda kb: kb[1])[0] == 3
    proba = model.predict_proba(CENTRES)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, rtol=1e-12)
    assert (proba.max(axis=1) > 0.99).all()


def test_weights_scale_free_and_in_caller_order():
    pts = blobs(800)
    w = np.random.default_rng(1).uniform(0.5, 2.0, len(pts)).astype(np.float32)
    cloud = attn.PointCloud(pts)
    a = attn.fit_gmm(cloud, w, k=3)
    b = attn.fit_gmm(cloud, w * 37.0, k=3)
    np.testing.assert_allclose(a.means, b.means, rtol=1e-6, atol=1e-9)
    # zero weight on the first blob: its points must not attract a component
    w2 = np.where(np.arange(len(pts)) < 800, 0.0, 1.0).astype(np.float32)
    c = attn.fit_gmm(cloud, w2, k=2)
    np.testing.assert_allclose(sort_by_y(c.means), CENTRES[1:], atol=0.01)


def test_model_json_round_trip():
    cloud = attn.PointCloud(blobs(500))
    m = attn.fit_gmm(cloud, np.ones(1500), k=3, background=True)
    text = m.to_json()
    r = attn.GaussianMixture.from_json(text)
    assert r.to_json() == text
    np.testing.assert_array_equal(r.means, m.means)
    np.testing.assert_array_equal(r.covariances, m.covariances)
    assert r.names == m.names and r.background_weight == m.background_weight
    assert json.loads(text)["components"][0]["name"] == m.names[0]
    with pytest.raises(attn.FormatError):
        attn.GaussianMixture.from_json('{"components": 3}')


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 4), st.booleans())
def test_any_fit_round_trips_through_json(seed, k, background):
    cloud = attn.PointCloud(blobs(500))
    weights = np.random.default_rng(seed).uniform(0.05, 5.0, 1500)
    m = attn.fit_gmm(cloud, weights, k=k, max_iterations=5, seed=seed, background=background)
    r = attn.GaussianMixture.from_json(m.to_json())
    np.testing.assert_array_equal(r.weights, m.weights)
    np.testing.assert_array_equal(r.means, m.means)


def test_fit_errors():
    cloud = attn.PointCloud(blobs(100))
    with pytest.raises(attn.FitError, match="zero"):
        attn.fit_gmm(cloud, np.zeros(300))
    with pytest.raises(ValueError, match="weights has 3 entries"):
        attn.fit_gmm(cloud, np.ones(3))
    with pytest.raises(ValueError, match="weight_model"):
        attn.fit_gmm(cloud, np.ones(300), weight_model="heavy")
    assert issubclass(attn.FitError, attn.AttnError)


def look_at_rep103(eye, target):
    """A ROS (x forward, z up) quaternion [x, y, z, w] looking from eye to target."""
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    left = np.cross([0, 0, 1.0], f)
    left /= np.linalg.norm(left)
    up = np.cross(f, left)
    r = np.column_stack([f, left, up])
    w = np.sqrt(max(0.0, 1 + np.trace(r))) / 2
    x = (r[2, 1] - r[1, 2]) / (4 * w)
    y = (r[0, 2] - r[2, 0]) / (4 * w)
    z = (r[1, 0] - r[0, 1]) / (4 * w)
    return [x, y, z, w]


def test_tracker_follows_the_component_looked_at():
    pts = blobs(2000)
    cloud = attn.PointCloud(pts)
    model = attn.fit_gmm(cloud, np.ones(len(pts)), k=3)
    tracker = attn.Tracker(cloud, model, attn.Pyramid(30), hmm=False)
    eye = np.array([0.0, 0.0, 1.0])
    order = np.argsort(model.means[:, 1])
    for j in order:
        p = tracker.update(eye, look_at_rep103(eye, model.means[j]), 0)
        assert tracker.target == model.names[j]
        assert p.argmax() == j and p.sum() == pytest.approx(1.0)
        assert tracker.status == "ok"
    tracker.update(eye, [0, 0, 1, 0], 1)  # turned 180° about z: looking away from everything
    assert tracker.target is None and tracker.status == "empty_view"
    tracker.update([np.nan] * 3, [0, 0, 0, 1], 2)
    assert tracker.status == "no_pose"


def test_tracker_update_many_equals_update_and_hmm_suppresses_a_glance():
    pts = blobs(2000)
    cloud = attn.PointCloud(pts)
    model = attn.fit_gmm(cloud, np.ones(len(pts)), k=3)
    eye = np.array([0.0, 0.0, 1.0])
    left, right = np.argmin(model.means[:, 1]), np.argmax(model.means[:, 1])
    seq = [left] * 30 + [right] * 2 + [left] * 30 + [right] * 30
    poses = np.array([np.hstack([eye, look_at_rep103(eye, model.means[j])]) for j in seq])
    ts = np.arange(len(seq), dtype=np.int64) * 33_333_333
    a = attn.Tracker(cloud, model, attn.Pyramid(30))
    out = a.update_many(poses, ts)
    b = attn.Tracker(cloud, model, attn.Pyramid(30))
    post = np.array([b.update(p[:3], p[3:], int(t)) for p, t in zip(poses, ts)])
    np.testing.assert_allclose(out["posterior"], post, rtol=1e-12)
    names = model.names
    assert out["target"][31] == names[left], "a 2-frame glance got through the HMM"
    assert out["target"][-1] == names[right], "the HMM did not follow a 30-frame look"
    assert out["posterior"].shape == (len(seq), len(a.state_names))
    assert a.state_names[-1] == "none"


def test_a_target_split_over_two_components_is_one_name():
    """Two components named after one target: the posterior is per name, summed over them, and
    the target is that name, as in track.csv."""
    pts = blobs(2000)
    cloud = attn.PointCloud(pts)
    model = attn.fit_gmm(cloud, np.ones(len(pts)), k=3)
    data = json.loads(model.to_json())
    order = np.argsort(model.means[:, 1])
    for j in order[:2]:  # the two leftmost blobs are one target, "left"
        data["components"][j]["name"] = "left"
    merged = attn.GaussianMixture.from_json(json.dumps(data))
    tracker = attn.Tracker(cloud, merged, attn.Pyramid(30), hmm=False)
    assert tracker.state_names == ["left", model.names[order[2]], "none"]
    eye = np.array([0.0, 0.0, 1.0])
    for j in order[:2]:
        p = tracker.update(eye, look_at_rep103(eye, model.means[j]), 0)
        assert len(p) == 3 and p.sum() == pytest.approx(1.0)
        assert tracker.target == "left" and tracker.confidence == pytest.approx(p[0])


def test_cloud_and_model_pickle_for_process_pools():
    import pickle

    pts = blobs(500)
    pts[7] = np.nan  # a dropped point stays dropped, in its place
    cloud = attn.PointCloud(pts)
    back = pickle.loads(pickle.dumps(cloud))
    assert (len(back), back.n_finite, back.leaf_count) == (len(cloud), cloud.n_finite, cloud.leaf_count)
    np.testing.assert_array_equal(back.points(), cloud.points())
    model = attn.fit_gmm(cloud, np.ones(len(pts)), k=3)
    again = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(again.means, model.means)
    assert again.names == model.names


def test_bad_arrays_say_what_shape_was_expected():
    with pytest.raises(ValueError, match=r"\(N, 3\) array .* shape \(6,\)"):
        attn.PointCloud(np.zeros(6))
    cloud = attn.PointCloud(blobs(100))
    weights = np.ones(100)
    weights[3] = np.nan
    with pytest.raises(ValueError, match="entry 3 is NaN"):
        attn.fit_gmm(cloud, weights, k=2)
    weights[3] = -1
    with pytest.raises(ValueError, match="finite and ≥ 0.*entry 3 is -1"):
        attn.fit_gmm(cloud, weights, k=2)
    with pytest.raises(ValueError, match=r"\(N,\) array .* shape \(100, 2\)"):
        attn.fit_gmm(cloud, np.ones((100, 2)), k=2)
