"""MEW driving the temperature of a minimal soft actor-critic written in
PyTorch: taskgeo's scheduler is stepped once per gradient step with the most
recent rewards, and its alpha weighs the entropy term of the actor's loss.

    PYTHONPATH=build/python /usr/bin/python3 examples/mew_sac_temperature.py [STEPS]

The task is a one-step continuous bandit (reward -(a - 0.5)^2 plus noise) so
that the example runs in seconds on a CPU; the point is the wiring, not the
task. Needs PyTorch (Debian: python3-torch); without it the example says so
and exits 0.
"""
import sys

import numpy as np

import taskgeo

try:
    import torch
except ImportError:
    print("skipped: PyTorch is not installed (Debian: apt-get install python3-torch)")
    sys.exit(0)

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
torch.manual_seed(0)
rng = np.random.default_rng(0)

# A Gaussian policy with a learned mean and log-std, and a critic Q(a).
policy = torch.nn.Parameter(torch.tensor([0.0, 0.0]))  # mean, log std
critic = torch.nn.Sequential(torch.nn.Linear(1, 32), torch.nn.Tanh(), torch.nn.Linear(32, 1))
actor_opt = torch.optim.Adam([policy], lr=3e-3)
critic_opt = torch.optim.Adam(critic.parameters(), lr=3e-3)

# Sokal window: with i.i.d. rewards the full window sums noise lags and can go
# negative (clipped to 0, so beta would jump by eta / sqrt(eps)).
scheduler = taskgeo.TemperatureScheduler(mode="mew", alpha0=0.2, eta=5e-3, recency=500, warmup=100, window="sokal")
rewards = []
for step in range(1, steps + 1):
    # Act, observe a reward, keep the recency window of rewards.
    with torch.no_grad():
        a = policy[0] + policy[1].exp() * torch.randn(64)
    r = -(a - 0.5) ** 2 + 0.1 * torch.from_numpy(rng.normal(size=64)).float()
    rewards.extend(r.tolist())
    rewards = rewards[-500:]

    # Critic: regress Q(a) on the observed rewards.
    critic_loss = ((critic(a[:, None]).squeeze(1) - r) ** 2).mean()
    critic_opt.zero_grad()
    critic_loss.backward()
    critic_opt.step()

    # Actor: maximise Q(a) + alpha H(pi) with the scheduler's alpha.
    noise = torch.randn(64)
    sample = policy[0] + policy[1].exp() * noise
    log_pi = -0.5 * noise ** 2 - policy[1] - 0.5 * np.log(2 * np.pi)
    report = scheduler.update(np.asarray(rewards), mean_log_pi=float(log_pi.mean()), step=step)
    actor_loss = (report.alpha * log_pi - critic(sample[:, None]).squeeze(1)).mean()
    actor_opt.zero_grad()
    actor_loss.backward()
    actor_opt.step()

    if step % (steps // 10) == 0:
        print(f"step {step:5d}: alpha {report.alpha:.4f} (friction {report.friction:.3g}), "
              f"mean {policy[0].item():+.3f}, std {policy[1].exp().item():.3f}")
