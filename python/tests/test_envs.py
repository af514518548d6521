"""The Gymnasium environments: defaults, checker, seeds, vector = single, options, bad input."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dpbench  # noqa: F401  (registers the environments)


def rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(np.array([a]))
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def test_defaults_are_the_benchmarks():
    env = gymnasium.make("dpbench/Pendubot-v0")
    u = env.unwrapped
    assert (u.dt, u.episode_steps) == (0.002, 5000)
    # the shipped A.0 leaderboard model's limit on the shoulder
    assert env.action_space.shape == (1,) and env.action_space.high[0] == 6.0 and env.action_space.low[0] == -6.0
    assert env.observation_space.shape == (4,) and env.observation_space.dtype == np.float64
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float64 and np.array_equal(obs, np.zeros(4)), "no resets: from hanging down at rest"
    steps, trunc = 0, False
    while not trunc:
        obs, r, term, trunc, _ = u.step(np.zeros(1))
        assert not term
        steps += 1
    assert steps == 5000, "episodes of 10 s"
    with pytest.raises(ValueError, match="reset"):
        u.step(np.zeros(1))
    acro = gymnasium.make("dpbench/Acrobot-v0")
    assert acro.action_space.high[0] == 6.0  # C.0 leaderboard model, elbow


def test_default_reward_is_the_shipped_recipes_at_the_envs_dt():
    env = gymnasium.make("dpbench/Pendubot-v0").unwrapped
    env.reset(seed=1)
    # hanging down at rest stays at rest under zero torque: r = −q1 π² (q = [8, 5, .1, .1]) × dt/0.01
    obs, r, *_ = env.step(np.zeros(1))
    assert np.array_equal(obs, np.zeros(4))
    assert abs(r - (-8.0 * math.pi**2 * 0.002 / 0.01)) < 1e-12
    # the training environment's arguments: dt 0.01, its torque bound 5 N·m, episodes of 500 steps
    train = gymnasium.make(
        "dpbench/Pendubot-v0", dt=0.01, torque_limit=5.0, episode_steps=500, frictionless=True, start_noise=[0.01, 0.05]
    ).unwrapped
    assert train.action_space.high[0] == 5.0 and train.episode_steps == 500
    obs, _ = train.reset(seed=0)
    # the training start: o = [−1, −1, 0, 0] + 0.01·U[0,1) − [0, 0, 0.05, 0.05] (normalised, v_max 20)
    assert 0 <= obs[0] < 0.01 * math.pi and -0.05 * 20 <= obs[2] < -0.04 * 20
    custom = gymnasium.make("dpbench/Pendubot-v0", reward_fn=lambda s, a, s2: 3.0 + a[0]).unwrapped
    custom.reset(seed=0)
    assert custom.step(np.array([0.5]))[1] == 3.5
    # a changed reward key is taken, the others stay the recipe's
    mine = gymnasium.make("dpbench/Pendubot-v0", reward={"q": [1.0, 0.0, 0.0, 0.0]}).unwrapped
    mine.reset(seed=0)
    assert abs(mine.step(np.zeros(1))[1] - (-(math.pi**2) * 0.2)) < 1e-12


def test_env_checker_passes():
    for name in ("dpbench/Pendubot-v0", "dpbench/Acrobot-v0"):
        check_env(gymnasium.make(name).unwrapped, skip_render_check=True)
    check_env(
        gymnasium.make("dpbench/Pendubot-v0", randomise={"torque_noise": {"probability": 1.0, "range": [0.1, 0.3]}}).unwrapped,
        skip_render_check=True,
    )


RANDOMISED = dict(
    randomise={
        "measurement_noise": {"probability": 0.5, "range": [0.0, 0.2], "components": "posvel"},
        "torque_noise": {"probability": 0.5, "range": [0.0, 0.5]},
        "response": {"probability": 0.5, "range": [0.5, 1.5]},
        "delay": {"probability": 0.5, "range": [0.0, 0.01]},
        "model": {"m2": {"probability": 0.5, "relative": [0.8, 1.2]}},
    },
    episode_steps=40,
)


def test_seeds_reproduce():
    actions = np.random.default_rng(0).uniform(-3, 3, 100)
    a = gymnasium.make("dpbench/Pendubot-v0", **RANDOMISED).unwrapped
    b = gymnasium.make("dpbench/Pendubot-v0", **RANDOMISED).unwrapped
    for seed in (3, 4):
        xa, ra = rollout(a, actions, seed)
        xb, rb = rollout(b, actions, seed)
        assert np.array_equal(xa, xb) and np.array_equal(ra, rb)
    x3, _ = rollout(a, actions, 3)
    x4, _ = rollout(a, actions, 4)
    assert not np.array_equal(x3, x4), "another seed draws other episodes"
    # reset without a seed continues the stream: a second episode differs from the first
    a.reset(seed=3)
    first = [a.step(np.array([u]))[0] for u in actions[:40]]
    a.reset()
    second = [a.step(np.array([u]))[0] for u in actions[:40]]
    assert not np.array_equal(first, second)


def test_vector_and_single_environments_agree():
    n, seed = 3, 11
    vec = gymnasium.make_vec("dpbench/Pendubot-v0", num_envs=n, vectorization_mode="vector_entry_point", **RANDOMISED)
    singles = [gymnasium.make("dpbench/Pendubot-v0", **RANDOMISED).unwrapped for _ in range(n)]
    obs, _ = vec.reset(seed=seed)
    for i, e in enumerate(singles):
        o, _ = e.reset(seed=seed + i)
        assert np.array_equal(o, obs[i])
    rng = np.random.default_rng(1)
    ended = np.zeros(n, dtype=bool)
    autoresets = 0
    for _ in range(100):  # past two episodes of 40 steps: next-step autoreset included
        actions = rng.uniform(-6, 6, (n, 1))
        obs, rew, term, trunc, _ = vec.step(actions)
        for i, e in enumerate(singles):
            if ended[i]:
                o, _ = e.reset()
                assert np.array_equal(o, obs[i]) and rew[i] == 0.0
                autoresets += 1
                continue
            o, r, t, tr, _ = e.step(actions[i])
            assert np.array_equal(o, obs[i]) and r == rew[i] and (t, tr) == (term[i], trunc[i])
        ended = term | trunc
    assert autoresets == 2 * n


def test_x0_option_and_randomised_imperfections():
    env = gymnasium.make("dpbench/Pendubot-v0").unwrapped
    x0 = [0.1, -0.2, 0.3, 0.0]
    obs, _ = env.reset(seed=0, options={"x0": x0})
    assert obs.tolist() == x0
    with pytest.raises(ValueError, match="unknown key `x1`"):
        env.reset(options={"x1": x0})
    zeros = np.zeros(200)
    nominal, _ = rollout(env, zeros, 0)
    # a delay of 10 ms is 5 steps of 2 ms: the observation after step k is the state after step k − 5
    late = gymnasium.make(
        "dpbench/Pendubot-v0", x0=[0.5, 0.0, 0.0, 0.0], randomise={"delay": {"probability": 1.0, "range": [0.01, 0.01]}}
    ).unwrapped
    now = gymnasium.make("dpbench/Pendubot-v0", x0=[0.5, 0.0, 0.0, 0.0]).unwrapped
    xl, _ = rollout(late, zeros, 0)
    xn, _ = rollout(now, zeros, 0)
    assert np.array_equal(xl[10:], xn[5:-5])
    noisy = gymnasium.make("dpbench/Pendubot-v0", randomise={"torque_noise": {"probability": 1.0, "range": [0.5, 0.5]}}).unwrapped
    xt, _ = rollout(noisy, zeros, 0)
    assert np.abs(xt - nominal).max() > 1e-6
    # resets of simulation v3: the reset controller drives the robot away from rest under zero torque
    v3 = gymnasium.make("dpbench/Pendubot-v0", resets={"count": 2}, episode_steps=5000).unwrapped
    xr, _ = rollout(v3, np.zeros(5000), 0)
    assert np.abs(xr).max() > 0.1 and np.abs(nominal).max() == 0.0


def test_bad_input_raises_and_kills_nothing(tmp_path):
    with pytest.raises(ValueError, match=r"dpbench/Pendubot-v0: key `model`: .*nope\.toml"):
        gymnasium.make("dpbench/Pendubot-v0", model=str(tmp_path / "nope.toml"))
    with pytest.raises(ValueError, match="key `dtt`: unknown key"):
        gymnasium.make("dpbench/Pendubot-v0", dtt=0.01)
    with pytest.raises(ValueError, match="key `dt`: expected a number > 0"):
        gymnasium.make("dpbench/Pendubot-v0", dt=-1.0)
    with pytest.raises(ValueError, match=r"key `randomise.delay.mode`: expected `posvel` or `vel`"):
        gymnasium.make("dpbench/Pendubot-v0", randomise={"delay": {"probability": 1, "range": [0, 0.01], "mode": "x"}})
    with pytest.raises(ValueError, match="key `integrator`"):
        gymnasium.make("dpbench/Pendubot-v0", integrator="rk5")
    env = gymnasium.make("dpbench/Pendubot-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action of shape \(2,\): expected shape \(1,\)"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="action NaN: expected a finite torque"):
        env.step(np.array([np.nan]))
    obs, *_ = env.step(np.zeros(1))  # still alive and stepping
    assert np.isfinite(obs).all()
    for n in (0, -1, dpbench.MAX_ENVS + 1):
        with pytest.raises(ValueError, match=rf"num_envs = {n}: expected an integer in 1..={dpbench.MAX_ENVS}"):
            gymnasium.make_vec("dpbench/Pendubot-v0", num_envs=n, vectorization_mode="vector_entry_point")
    vec = gymnasium.make_vec("dpbench/Acrobot-v0", num_envs=4, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions of shape \(3, 1\): expected \(4, 1\)"):
        vec.step(np.zeros((3, 1)))
    bad = np.zeros((4, 1))
    bad[2] = np.inf
    with pytest.raises(ValueError, match=r"actions\[2\]: action inf: expected a finite torque"):
        vec.step(bad)
    obs, *_ = vec.step(np.zeros((4, 1)))
    assert obs.shape == (4, 4)


def test_a_diverging_episode_terminates_with_its_reason():
    # Euler at a huge step blows up: the episode ends as a failure, not a crash
    env = gymnasium.make("dpbench/Pendubot-v0", integrator="euler", dt=0.5, x0=[1.0, 1.0, 5.0, 5.0]).unwrapped
    env.reset(seed=0)
    for _ in range(1000):
        obs, r, term, trunc, info = env.step(np.array([6.0]))
        if term:
            break
    assert term and "diverged" in info["failure"] and np.isfinite(obs).all()


def test_a_rollout_equals_dpbench_simulate_bit_for_bit(tmp_path, repo, dpbench_bin):
    import subprocess

    import pyarrow.parquet as pq

    model = repo / "scenarios" / "models" / "design_C.1_model_1.0.toml"  # with friction
    x0, dt, steps = [0.3, -0.2, 0.5, -1.0], 0.004, 300
    for integrator in ("rk4", "euler"):
        env = gymnasium.make(
            "dpbench/Acrobot-v0", model=str(model), x0=x0, dt=dt, integrator=integrator, episode_steps=steps
        ).unwrapped
        torques = np.random.default_rng(7).uniform(-6, 6, steps)
        xs, _ = rollout(env, torques, 0)
        t, rows = 0.0, []
        for u in torques:
            rows.append(f"{t!r},0.0,{float(u)!r}")
            t += dt
        (tmp_path / "u.csv").write_text("t,u1,u2\n" + "\n".join(rows) + "\n")
        (tmp_path / "replay.toml").write_text('type = "replay"\ntrace = "u.csv"\n')
        out = tmp_path / f"trace_{integrator}.parquet"
        p = subprocess.run(
            [dpbench_bin, "simulate", "--model", model, "--robot", "acrobot", "--controller", tmp_path / "replay.toml",
             "--x0", ",".join(map(repr, x0)), "--dt", repr(dt), "--t-final", repr(steps * dt),
             "--integrator", integrator, "--out", out],
            capture_output=True, text=True,
        )
        assert p.returncode == 0, p.stderr
        trace = pq.read_table(out)
        sim = np.column_stack([trace[c].to_numpy() for c in ("q1", "q2", "dq1", "dq2")])
        # the CLI's loop runs while the accumulated time is below t_final: one step more at most
        assert len(sim) >= steps + 1
        sim = sim[: steps + 1]
        assert np.array_equal(sim, xs), f"{integrator}: max |Δ| {np.abs(sim - xs).max()}"
        assert np.array_equal(trace["u2_cmd"].to_numpy()[:steps], torques)
