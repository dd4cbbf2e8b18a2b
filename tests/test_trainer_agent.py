"""Networks and the E2TD3 agent: losses, targets, train/eval modes, save/load, export."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from nav_core.errors import PolicyError
from nav_core.policy import load_policy
from nav_core_trainer.learning.agent import AgentConfig, E2TD3Agent, near_obstacle
from nav_core_trainer.learning.export import export_actor
from nav_core_trainer.learning.networks import (
    NETWORKS,
    FastActor,
    FastCritic,
    LeanCostmapEncoder,
    make_networks,
)
from nav_core_trainer.learning.replay import Batch

LOW = np.array([-0.5, -1.5], dtype=np.float32)
HIGH = np.array([1.5, 1.5], dtype=np.float32)
SMALL = {"channels": (4, 8), "hidden": (32, 16)}


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Any:
    """Tiny networks run fastest on one thread, and the CI machine is shared."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _agent(network: str = "fast", **kw: object) -> E2TD3Agent:
    torch.manual_seed(0)
    cfg = AgentConfig(device="cpu", network=network, net_kwargs=dict(SMALL), **kw)  # type: ignore[arg-type]
    return E2TD3Agent(cfg)


def _obs(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "costmap": rng.integers(0, 256, size=(n, 60, 60), dtype=np.uint8),
        "velocity": rng.uniform(LOW, HIGH, size=(n, 2)).astype(np.float32),
        "waypoint": rng.uniform(-2, 2, size=(n, 2)).astype(np.float32),
    }


def _batch(n: int = 16, seed: int = 0) -> Batch:
    rng = np.random.default_rng(seed + 100)
    t = {k: torch.from_numpy(v) for k, v in _obs(n, seed).items()}
    t2 = {k: torch.from_numpy(v) for k, v in _obs(n, seed + 1).items()}

    def f(x: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.asarray(x, dtype=np.float32))

    return Batch(
        obs=t,
        action=f(rng.uniform(LOW, HIGH, size=(n, 2))),
        expert_action=f(rng.uniform(LOW, HIGH, size=(n, 2))),
        reward=f(rng.normal(size=(n, 1))),
        next_obs=t2,
        terminated=f(np.zeros((n, 1))),
        truncated=f(np.zeros((n, 1))),
    )


def _norm(a: torch.Tensor) -> torch.Tensor:
    """Env units -> [-1, 1], written out by hand for the tests."""
    low, high = torch.from_numpy(LOW), torch.from_numpy(HIGH)
    return (a - low) / (high - low) * 2.0 - 1.0


@pytest.mark.parametrize("network", NETWORKS)
def test_critic_heads_return_one_value_each_and_actor_respects_bounds(network: str) -> None:
    torch.manual_seed(0)
    actor, critic = make_networks(network, action_low=LOW, action_high=HIGH, **SMALL)
    actor.eval()
    critic.eval()
    o = {k: torch.from_numpy(v) for k, v in _obs(5, 0).items()}
    q1, q2 = critic(o["costmap"], o["velocity"], o["waypoint"], torch.zeros(5, 2))
    assert q1.shape == (5, 1)
    assert q2.shape == (5, 1)
    assert torch.equal(critic.q1(o["costmap"], o["velocity"], o["waypoint"], torch.zeros(5, 2)), q1)
    # push the pre-tanh output far out: the action must sit on the bounds, not beyond
    with torch.no_grad():
        actor.head[-1].bias.copy_(torch.tensor([50.0, -50.0]))
    a = actor(o["costmap"], o["velocity"], o["waypoint"])
    assert torch.allclose(a, torch.tensor([[1.5, -1.5]]).expand(5, 2))


def test_act_uses_eval_mode_and_leaves_batchnorm_stats_alone() -> None:
    agent = _agent("paper")
    bn = agent.actor.encoder.costmap.net[2]
    before = bn.running_mean.clone(), bn.running_var.clone(), int(bn.num_batches_tracked)
    obs = _obs(4, 1)
    a1 = agent.act(obs)
    a2 = agent.act(obs)
    np.testing.assert_array_equal(a1, a2)
    # a single observation gives the same action as its row in a batch (no batch statistics)
    np.testing.assert_allclose(agent.act({k: v[2] for k, v in obs.items()}), a1[2], atol=1e-6)
    assert torch.equal(bn.running_mean, before[0])
    assert torch.equal(bn.running_var, before[1])
    assert int(bn.num_batches_tracked) == before[2]
    assert not agent.actor.training
    assert a1.dtype == np.float32
    assert np.all(a1 >= LOW)
    assert np.all(a1 <= HIGH)


def test_exploration_noise_is_added_and_clipped_to_bounds() -> None:
    agent = _agent()
    obs = _obs(256, 2)
    clean = agent.act(obs)
    noisy = agent.act(obs, noise_std=0.1)
    assert not np.allclose(clean, noisy)
    diff_norm = (noisy - clean) / ((HIGH - LOW) / 2)
    assert 0.07 < diff_norm.std() < 0.13  # noise std is 0.1 of the half-range
    wild = agent.act(obs, noise_std=100.0)
    assert np.all(wild >= LOW)
    assert np.all(wild <= HIGH)


@pytest.mark.parametrize("network", NETWORKS)
@pytest.mark.parametrize(
    ("lam", "normalize"), [(0.0, False), (0.0, True), (1.0, False), (2.5, True)]
)
def test_actor_loss_is_minus_q1_plus_lambda_mse(lam: float, normalize: bool, network: str) -> None:
    agent = _agent(network, lam=lam, normalize_lambda=normalize)
    batch = _batch()
    agent.actor.train()
    agent.critic.eval()
    loss, metrics = agent.actor_loss(batch)
    # independent computation: env-unit action from forward(), normalised by hand
    o = batch.obs
    pi = _norm(agent.actor(o["costmap"], o["velocity"], o["waypoint"]))
    q = agent.critic.q1(o["costmap"], o["velocity"], o["waypoint"], pi)
    q_term = -q.mean()
    if normalize and lam > 0:  # TD3 (lam = 0) is never rescaled
        q_term = q_term / q.abs().mean()
    mse = ((pi - _norm(batch.expert_action).clamp(-0.98, 0.98)) ** 2).mean()
    expected = q_term + lam * mse
    assert loss.item() == pytest.approx(expected.item(), rel=1e-5, abs=1e-6)
    assert metrics["bc_mse"] == pytest.approx(mse.item(), rel=1e-5)
    if lam == 0.0:
        assert loss.item() == pytest.approx(-q.mean().item(), rel=1e-5)


def test_near_obstacle_reads_the_inscribed_centre_of_the_costmap() -> None:
    costmap = torch.zeros((4, 60, 60), dtype=torch.uint8)
    costmap[0, 29, 30] = 253  # inscribed at one of the 2 x 2 centre pixels
    costmap[1, 30, 30] = 252  # inflated only: not at the obstacle
    costmap[2, 28, 30] = 254  # lethal, but off the centre
    costmap[3, 30, 29] = 254
    assert near_obstacle(costmap)[:, 0].tolist() == [1.0, 0.0, 0.0, 1.0]
    odd = torch.zeros((2, 5, 5), dtype=torch.uint8)
    odd[0, 2, 2] = 253
    odd[1, 1, 2] = 253
    assert near_obstacle(odd)[:, 0].tolist() == [1.0, 0.0]


def test_lam_near_obstacles_weights_the_expert_mse_of_samples_at_an_obstacle() -> None:
    batch = _batch()
    near = torch.zeros(len(batch.action), dtype=torch.bool)
    near[::2] = True  # every other sample at an obstacle
    batch.obs["costmap"][:, 29:31, 29:31] = torch.where(near, 253, 0).to(torch.uint8)[:, None, None]
    plain, weighted = _agent(lam=2.0), _agent(lam=2.0, lam_near_obstacles=3.0)
    for a in (plain, weighted):
        a.actor.train()
        a.critic.eval()
    loss0, metrics0 = plain.actor_loss(batch)
    loss1, metrics1 = weighted.actor_loss(batch)
    o = batch.obs
    pi = _norm(plain.actor(o["costmap"], o["velocity"], o["waypoint"]))
    per_sample = ((pi - _norm(batch.expert_action).clamp(-0.98, 0.98)) ** 2).mean(-1)
    extra = 2.0 * 3.0 * per_sample[near].sum() / len(per_sample)
    assert (loss1 - loss0).item() == pytest.approx(extra.item(), rel=1e-4)
    assert metrics1["bc_mse"] == pytest.approx(metrics0["bc_mse"])  # the log stays unweighted


def test_expert_term_pulls_the_policy_towards_the_expert() -> None:
    agent = _agent(lam=1.0, normalize_lambda=True, actor_lr=3e-3, policy_delay=1)
    batch = _batch(8)
    batch.expert_action[:] = torch.tensor([1.2, 0.9])
    agent.actor.train()
    first = agent.actor_loss(batch)[1]["bc_mse"]
    for _ in range(15):
        agent.update(batch)
    agent.actor.train()
    assert agent.actor_loss(batch)[1]["bc_mse"] < 0.5 * first


def test_target_bootstraps_on_truncation_and_not_on_termination() -> None:
    agent = _agent(policy_noise=0.0, gamma=0.9)
    batch = _batch(3)
    batch.terminated[:] = torch.tensor([[0.0], [0.0], [1.0]])
    batch.truncated[:] = torch.tensor([[0.0], [1.0], [0.0]])
    y = agent.critic_target_value(batch)
    nx = batch.next_obs
    with torch.no_grad():
        a_next = _norm(agent.actor_target(nx["costmap"], nx["velocity"], nx["waypoint"]))
        q1, q2 = agent.critic_target(nx["costmap"], nx["velocity"], nx["waypoint"], a_next)
        q_min = torch.minimum(q1, q2)
    expected = batch.reward + 0.9 * torch.tensor([[1.0], [1.0], [0.0]]) * q_min
    torch.testing.assert_close(y, expected, rtol=1e-5, atol=1e-6)
    assert y[2, 0].item() == batch.reward[2, 0].item()  # terminal: no bootstrap
    assert abs(y[1, 0].item() - batch.reward[1, 0].item()) > 1e-4  # truncated: bootstraps
    assert not agent.actor_target.training
    assert not agent.critic_target.training


def test_an_n_step_batch_bootstraps_with_its_own_discount() -> None:
    agent = _agent(policy_noise=0.0, gamma=0.9)
    batch = _batch(3)
    batch.terminated[:] = 0.0
    one_step = agent.critic_target_value(batch)
    q_min = (one_step - batch.reward) / 0.9
    batch.discount = torch.tensor([[0.9], [0.81], [0.729]])  # 1, 2 and 3 steps summed
    torch.testing.assert_close(
        agent.critic_target_value(batch), batch.reward + batch.discount * q_min
    )


def test_target_smoothing_noise_is_clipped() -> None:
    agent = _agent(policy_noise=5.0, noise_clip=0.5)
    nx = _batch(64).next_obs
    with torch.no_grad():
        a0 = _norm(agent.actor_target(nx["costmap"], nx["velocity"], nx["waypoint"]))
    a1 = agent.smoothed_target_action(nx)
    a2 = agent.smoothed_target_action(nx)
    assert not torch.equal(a1, a2)  # fresh noise each call
    for a in (a1, a2):
        assert torch.all((a - a0).abs() <= 0.5 + 1e-6)
        assert torch.all(a.abs() <= 1.0)
    # with sigma = 5, P(|noise| > 0.5) = 92 %: most draws sit exactly on the clip
    inside = a0.abs() < 0.5
    on_clip = ((a1 - a0).abs()[inside] - 0.5).abs() < 1e-5
    assert on_clip.float().mean().item() > 0.75
    quiet = _agent(policy_noise=0.0)
    with torch.no_grad():
        b0 = _norm(quiet.actor_target(nx["costmap"], nx["velocity"], nx["waypoint"]))
    torch.testing.assert_close(quiet.smoothed_target_action(nx), b0, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("network", NETWORKS)
def test_policy_delay_and_modes_after_update(network: str) -> None:
    agent = _agent(network)
    batch = _batch(8)
    actor0 = [p.clone() for p in agent.actor.parameters()]
    target0 = [p.clone() for p in agent.critic_target.parameters()]
    m1 = agent.update(batch)
    assert "actor_loss" not in m1
    assert all(torch.equal(a, b) for a, b in zip(actor0, agent.actor.parameters(), strict=True))
    assert all(
        torch.equal(a, b) for a, b in zip(target0, agent.critic_target.parameters(), strict=True)
    )
    m2 = agent.update(batch)
    assert "actor_loss" in m2
    assert not all(torch.equal(a, b) for a, b in zip(actor0, agent.actor.parameters(), strict=True))
    for net in (agent.actor, agent.critic, agent.actor_target, agent.critic_target):
        assert not net.training
    if network != "paper":
        return
    # BatchNorm running stats of the targets follow the online nets by Polyak averaging
    bn_t = agent.critic_target.enc1.costmap.net[2]
    bn = agent.critic.enc1.costmap.net[2]
    assert not torch.equal(bn_t.running_mean, torch.zeros_like(bn_t.running_mean))
    assert not torch.equal(bn_t.running_mean, bn.running_mean)


@pytest.mark.parametrize("network", NETWORKS)
def test_save_load_continues_identically(tmp_path: Path, network: str) -> None:
    a = _agent(network)
    batch = _batch(8)
    for _ in range(3):
        a.update(batch)
    a.act(_obs(2, 3), noise_std=0.1)
    a.save(tmp_path / "agent.pt")
    b = _agent(network)
    b.load(tmp_path / "agent.pt")
    np.testing.assert_array_equal(a.act(_obs(4, 4), 0.1), b.act(_obs(4, 4), 0.1))
    ma, mb = a.update(batch), b.update(batch)
    assert ma == mb
    for pa, pb in zip(a.critic.parameters(), b.critic.parameters(), strict=True):
        assert torch.equal(pa, pb)


@pytest.mark.parametrize("network", NETWORKS)
def test_export_gives_the_training_actors_actions(tmp_path: Path, network: str) -> None:
    agent = _agent(network)
    for _ in range(4):
        agent.update(_batch(8))  # move BatchNorm statistics off their initial values
    folder = export_actor(agent.actor, tmp_path / "export", extra={"algo": "e2td3"})
    policy = load_policy(folder)
    assert policy.metadata["action"]["low"] == LOW.tolist()
    assert policy.metadata["observation"]["costmap"]["shape"] == [60, 60]
    assert policy.metadata["algo"] == "e2td3"
    obs = _obs(7, 9)
    np.testing.assert_allclose(policy(obs), agent.act(obs), rtol=1e-5, atol=1e-6)
    single = {k: v[3] for k, v in obs.items()}
    assert policy(single).shape == (2,)
    np.testing.assert_allclose(policy(single), agent.act(single), rtol=1e-5, atol=1e-6)
    assert load_policy(folder / "actor.pt2").metadata == policy.metadata
    with pytest.raises(ValueError, match="costmap has shape"):
        policy({**single, "costmap": np.zeros((30, 30), np.uint8)})
    with pytest.raises(PolicyError, match=r"actor\.pt2"):
        load_policy(tmp_path)


# ---------------------------------------------------------------------------- fast network
def test_fast_network_shapes_range_and_one_shared_critic_encoder() -> None:
    torch.manual_seed(0)
    actor, critic = FastActor(LOW, HIGH), FastCritic(LOW, HIGH)  # default sizes
    o = {k: torch.from_numpy(v) for k, v in _obs(9, 5).items()}
    a = actor(o["costmap"], o["velocity"], o["waypoint"])
    assert a.shape == (9, 2)
    assert a.dtype == torch.float32
    assert torch.all(a >= torch.from_numpy(LOW))
    assert torch.all(a <= torch.from_numpy(HIGH))
    assert torch.all(actor.normalized(o["costmap"], o["velocity"], o["waypoint"]).abs() <= 1.0)
    q1, q2 = critic(o["costmap"], o["velocity"], o["waypoint"], torch.zeros(9, 2))
    assert q1.shape == (9, 1)
    assert q2.shape == (9, 1)
    assert not torch.equal(q1, q2)  # two heads, two values
    encoders = [m for m in critic.modules() if isinstance(m, LeanCostmapEncoder)]
    assert len(encoders) == 1  # the twin heads share ONE image encoder
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in critic.modules())
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in actor.modules())
    # the split interface gives what the plain call gives
    feats = critic.features(o["costmap"], o["velocity"], o["waypoint"])
    torch.testing.assert_close(critic.heads(feats, torch.zeros(9, 2))[1], q2)


def test_fast_encoder_max_pools_the_raw_costmap_to_half_resolution() -> None:
    """A single lethal cell anywhere in a 2x2 block reaches the 30x30 image (doors stay open)."""
    enc = LeanCostmapEncoder(60)
    seen = []
    enc.conv.register_forward_hook(lambda m, inp, out: seen.append(inp[0]))
    costmap = torch.zeros(1, 60, 60, dtype=torch.uint8)
    costmap[0, 11, 40] = 254
    enc(costmap)
    pooled = seen[0][0, 0]
    assert pooled.shape == (30, 30)
    assert pooled[5, 20].item() == pytest.approx(254 / 255)
    assert pooled.sum().item() == pytest.approx(254 / 255)
    with pytest.raises(ValueError, match="even costmap side"):
        LeanCostmapEncoder(59)


def test_fast_update_reuses_the_critic_features_for_the_actor_step() -> None:
    """The actor loss from the critic step's detached features equals the recomputed one."""
    agent = _agent("fast", lam=1.0)
    batch = _batch(12)
    o = batch.obs
    with torch.no_grad():
        feats = agent.critic.features(o["costmap"], o["velocity"], o["waypoint"])
    recomputed, _ = agent.actor_loss(batch)
    reused, _ = agent.actor_loss(batch, feats)
    assert reused.item() == pytest.approx(recomputed.item(), rel=1e-6)


def test_normalised_actor_loss_on_a_known_batch() -> None:
    """Q fixed at -200 everywhere and a constant policy: loss = 1 + lam * MSE exactly."""
    agent = _agent("fast", lam=0.5, normalize_lambda=True)
    with torch.no_grad():
        for head in (agent.critic.head1, agent.critic.head2):
            head[-1].weight.zero_()
            head[-1].bias.fill_(-200.0)
        agent.actor.head[-1].weight.zero_()
        agent.actor.head[-1].bias.copy_(torch.atanh(torch.tensor([0.5, -0.25])))
    batch = _batch(10)
    batch.expert_action[:] = torch.tensor([1.0, 0.0])  # normalised (0.5, 0.0)
    loss, metrics = agent.actor_loss(batch)
    mse = ((0.5 - 0.5) ** 2 + (-0.25 - 0.0) ** 2) / 2
    assert metrics["q_pi"] == pytest.approx(-200.0)
    assert metrics["bc_mse"] == pytest.approx(mse, abs=1e-6)
    assert loss.item() == pytest.approx(1.0 + 0.5 * mse, abs=1e-5)  # -(-200) / 200 = 1
    raw = _agent("fast", lam=0.5, normalize_lambda=False)
    raw.critic.load_state_dict(agent.critic.state_dict())
    raw.actor.load_state_dict(agent.actor.state_dict())
    assert raw.actor_loss(batch)[0].item() == pytest.approx(200.0 + 0.5 * mse, abs=1e-3)


def test_bc_targets_are_clipped_inside_the_tanh_range() -> None:
    agent = _agent(bc_target_clip=0.98)
    expert = torch.tensor([[1.5, -1.5], [-0.5, 1.5], [0.5, 0.0]])  # limits, limits, middle
    torch.testing.assert_close(
        agent.bc_target(expert), torch.tensor([[0.98, -0.98], [-0.98, 0.98], [0.0, 0.0]])
    )
    with pytest.raises(ValueError, match="bc_target_clip"):
        _agent(bc_target_clip=1.5)


@pytest.mark.parametrize("network", NETWORKS)
def test_bc_warm_start_lowers_the_mse_to_the_expert_on_a_fixed_batch(network: str) -> None:
    agent = _agent(network, actor_lr=3e-3)
    batch = _batch(32)
    agent.actor.eval()
    first = agent.actor_loss(batch)[1]["bc_mse"]
    critic0 = [p.clone() for p in agent.critic.parameters()]
    for _ in range(60):
        metrics = agent.bc_update(batch)
    agent.actor.eval()
    assert agent.actor_loss(batch)[1]["bc_mse"] < 0.3 * first
    assert metrics["bc_mse"] < 0.3 * first
    assert all(torch.equal(a, b) for a, b in zip(critic0, agent.critic.parameters(), strict=True))
    assert not agent.actor.training


def test_critic_warm_start_fits_the_value_and_leaves_the_actor_alone() -> None:
    """Critic-only TD steps on a terminal batch regress Q onto the rewards; sync copies."""
    agent = _agent(critic_lr=3e-3)
    batch = _batch(16)
    batch.terminated[:] = 1.0  # y = r: a plain regression
    actor0 = [p.clone() for p in agent.actor.parameters()]
    first = agent.critic_update(batch)["critic_loss"]
    for _ in range(150):
        last = agent.critic_update(batch)["critic_loss"]
    assert last < 0.2 * first
    assert all(torch.equal(a, b) for a, b in zip(actor0, agent.actor.parameters(), strict=True))
    agent.sync_targets()
    for a, b in zip(agent.critic.parameters(), agent.critic_target.parameters(), strict=True):
        assert torch.equal(a, b)
    for a, b in zip(agent.actor.parameters(), agent.actor_target.parameters(), strict=True):
        assert torch.equal(a, b)


def test_reward_scale_scales_the_td_target() -> None:
    batch = _batch(6)
    batch.terminated[:] = 1.0
    agent = _agent(reward_scale=0.1)
    torch.testing.assert_close(agent.critic_target_value(batch), 0.1 * batch.reward)


def test_unknown_network_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown network 'resnet'"):
        _agent("resnet")
