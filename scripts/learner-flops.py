#!/usr/bin/env python3
"""The arithmetic an adversarial learner must do per environment step, against the time the
physics leaves it: a floor under the 48-hour target for the grid that no product kernel can beat.

    scripts/learner-flops.py

Counts the multiply-adds of the networks' products (2 FLOP each; activations, Adam and
bookkeeping are left out, so every count is a lower bound) per environment step, at the
protocol's defaults: TRPO with 10 conjugate-gradient iterations on a fifth of the batch and one
line-search candidate (the least it evaluates), the value network refitted for 5 epochs, one
relabelling pass of the reward model, one policy forward pass while sampling. Policy and value
networks are 100-100 tanh (the paper); GAIL's discriminator is 100-100, EB-GAIL's auto-encoder
100-100-100-100. Per-iteration work (the reward model's 10 minibatch updates, evaluation) is
left out too: it is at most a few percent of a 50,000-step iteration's.

The target: whole iterations on two threads at most 15% below the physics alone, i.e. a step
may take at most 1/0.85 of the physics' time, which leaves the learner 0.176 of it on each of
two cores. The physics-alone rates on two threads are criterion's `end_to_end/TASK/physics/2t`
medians at commit 22c711b, physics build 2 (docs/performance.md); tasks without that
measurement are left out.
"""

PEAK = 210e9  # FMA loop, AVX-512, one core (docs/performance.md, commit 89315ba)
BEST_FAER = 157e9  # faer's best rate at our shapes, 64 x 100 x 100 (75% of the peak)
OUR_PASSES = 90e9  # our whole passes, activations included (43% of the peak)

# task: (obs, act, physics-alone environment steps per second on two threads)
TASKS = {
    "hopper": (11, 3, 106.7e3),
    "walker": (17, 6, 51.2e3),
    "half-cheetah": (17, 6, 25.2e3),
    "ant": (27, 8, 13.5e3),
}
HIDDEN = [100, 100]
CG_ITERATIONS, FISHER_FRACTION, VALUE_EPOCHS = 10, 0.2, 5


def forward(sizes):
    return 2 * sum(a * b for a, b in zip(sizes, sizes[1:]))


def backward(sizes):
    """Weight gradients of every layer and input gradients of all but the first."""
    return 2 * forward(sizes) - 2 * sizes[0] * sizes[1]


def flops_per_step(obs, act, reward_net):
    policy = [obs, *HIDDEN, act]
    value = [obs, *HIDDEN, 1]
    fp, bp = forward(policy), backward(policy)
    fv, bv = forward(value), backward(value)
    sampling = fp
    # Log-probabilities of the batch, the surrogate's gradient, the Fisher subsample's forward
    # pass, CG's Fisher-vector products (a forward-mode pass and a backward pass each), one
    # line-search candidate.
    trpo = fp + (fp + bp) + FISHER_FRACTION * fp + CG_ITERATIONS * FISHER_FRACTION * (fp + bp) + fp
    # The baseline's values for GAE and before the fit, then the fit's epochs.
    value_fit = 2 * fv + VALUE_EPOCHS * (fv + bv)
    relabel = forward(reward_net(obs + act))
    return sampling + trpo + value_fit + relabel


LEARNERS = {
    "gail": lambda d: [d, 100, 100, 1],
    "ebgail": lambda d: [d, 100, 100, 100, 100, d],
}


def main():
    print("| task | learner | FLOP per step | physics, 2 threads (us per step) | learner's budget, "
          "2 cores (us CPU) | floor at the peak | at faer's best | at our passes' rate |")
    print("|---|---|---|---|---|---|---|---|")
    for task, (obs, act, rate) in TASKS.items():
        physics = 1e6 / rate
        budget = 2 * (1 / 0.85 - 1) * physics
        for learner, net in LEARNERS.items():
            flops = flops_per_step(obs, act, net)

            def below(speed):
                # Two cores share the learner's work; the physics alone takes `physics`.
                step = physics + flops / speed / 2 * 1e6
                return f"{flops / speed * 1e6:.2f} us ({1 - physics / step:.0%} below)"

            print(f"| {task} | {learner} | {flops / 1e3:.0f}k | {physics:.1f} | {budget:.2f} | "
                  f"{below(PEAK)} | {below(BEST_FAER)} | {below(OUR_PASSES)} |")


if __name__ == "__main__":
    main()
