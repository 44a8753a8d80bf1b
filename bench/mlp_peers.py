#!/usr/bin/python3
"""Peer benchmark of the mlp plugin's training: our Levenberg-Marquardt and BPEA against scipy,
scikit-learn and PyTorch, on the same data, on the same machine, in one run.

Data. Two fault-free recordings of the ship plant are simulated with our CLI (`fdi simulate` of
examples/ship/paper_train_combinator.ini, --seed 1, and paper_train_separate.ini, --seed 2;
6000 samples each). The rows are built as chain::TrainingData::Assemble builds them: per recording,
rows k = 25..n-1 with x = [theta_m[k], Y_m[k], U_m[k-25]] and y = U_m[k]; the last
floor(0.2 * (n - 25)) rows of each recording are validation (9560 training and 2390 validation
rows). Inputs and target are standardised with the training rows' mean and std (ddof = 1). Our
side reads the same two files through csv_replay in a chain config written here; the script
checks that our saved network, evaluated here in numpy, gives the validation MSE our training
report states (to 1e-9 relative) and that its scaling equals the script's, and stops otherwise.

Network and methods. 3 inputs, 10 tanh neurons, one linear output, double precision, one thread
for everybody, no weight decay; one fit per seed 1..N (default 10):
  ours LM        `fdi train`, algorithm = lm, defaults otherwise (3 seeded restarts, early
                 stopping after 10 epochs without a better validation MSE); its trace is the
                 model file's history (seconds since the start of training, validation MSE).
  scipy LM       scipy.optimize.least_squares(method="lm") (MINPACK lmder), analytic Jacobian.
  sklearn L-BFGS MLPRegressor(solver="lbfgs", alpha=0, tol=0: no stop on a small gradient).
  sklearn Adam   MLPRegressor(solver="adam", alpha=0, batch_size=32, learning_rate_init=1e-3),
                 one partial_fit per epoch (the same optimiser state and shuffling stream as one
                 long fit, without sklearn's own stopping rule).
  torch L-BFGS   full-batch torch.optim.LBFGS(line_search_fn="strong_wolfe"), MSE loss.
  torch Adam     torch.optim.Adam(lr=1e-3), mini-batches of 32 reshuffled every epoch.
Initial weights are uniform in +-1/sqrt(fan_in) (numpy's and torch's seeded generators); the
exception is sklearn, whose public API only offers its own Glorot initialisation (seeded by
random_state = seed).

Traces. Every method yields (seconds since the start of its fit, validation MSE in raw units).
For the full-batch methods without a per-iteration hook (scipy, sklearn L-BFGS) and for torch
L-BFGS the objective is wrapped: each evaluated parameter vector whose training loss is below
every one evaluated before (the point the optimiser would hand back if stopped there; rejected
trial points are not counted) gets its validation MSE recorded, and the time spent in that
recording is subtracted from the clock. The Adam fits record after every epoch, likewise off the
clock. Every fit stops at its own convergence test or at the cap (--cap seconds of its clock,
default 15): the Adam fits run to the cap, the L-BFGS and scipy fits stop by their own tests
after a few seconds or at the cap, our LM stops by itself (early stopping) within a second or so.

Goal. best = the lowest validation MSE of any trace; goal = 1.05 * best. Per method: the seeds
whose trace reaches the goal within the cap, the median time to the goal (a miss counts as
infinity, so the median is a miss unless more than half of the seeds hit), the median of each
seed's best validation MSE, and the median time over ours. The targets: our LM at least 3 times
faster than the best peer at the median, with at least 9 of 10 seeds reaching the goal.

BPEA. Ours with algorithm = bpea, epochs 5, restarts 1 (time per epoch = update_seconds / 5: the
weight-update passes and each epoch's training-MSE pass, not the validation), against the same
per-sample SGD written in torch from the same initial weights (our SplitMix64 draw, reproduced
here): for each sample in order zero_grad, loss = 0.5 * sum((net(x_k) - y_k)^2), backward,
SGD step of length eta. Torch runs 5 whole epochs, each timed; ours is repeated 11 times; medians
are compared (target: ours at least 500 times faster). Both training MSEs after each epoch are
printed: from the same start they must agree.

Usage: bench/mlp_peers.py [--fdi PATH] [--seeds N] [--cap SECONDS] [--json PATH]
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse
import json
import math
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

try:
    import numpy as np
    import scipy
    import scipy.optimize
    import sklearn
    import torch
    from sklearn.neural_network import MLPRegressor
except ImportError as error:
    print(f"mlp_peers.py: {error}. Install the packages with:\n"
          "  apt-get install python3-numpy python3-scipy python3-sklearn python3-torch",
          file=sys.stderr)
    sys.exit(2)

REPO = Path(__file__).resolve().parent.parent
SHIP = REPO / "examples" / "ship"
DELAY = 25                  # U_m[-25]
VALIDATION_FRACTION = 0.2   # the [train] default
HIDDEN = 10
SIGMA_U2 = 0.05 ** 2        # variance of the speed sensor's noise, (m/s)^2
GOAL_FACTOR = 1.05
BPEA_EPOCHS = 5
BPEA_REPEATS = 11
LM_SPEEDUP_TARGET = 3.0
LM_HITS_TARGET = 9          # of 10 seeds
BPEA_SPEEDUP_TARGET = 500.0
PEERS = ("scipy LM", "sklearn L-BFGS", "sklearn Adam", "torch L-BFGS", "torch Adam")
OURS = "ours LM"

CHAIN_INI = """\
# Written by bench/mlp_peers.py: the speed estimator of examples/ship/mlp_speed.ini, trained on
# two recorded CSV files.
[plant]
plugin = csv_replay
file = {comb}

[data.comb]
plugin = csv_replay
file = {comb}

[data.sep]
plugin = csv_replay
file = {sep}

[train]
data = data.comb data.sep
seed = 1

[model.speed]
plugin = mlp
inputs = theta_m Y_m U_m[-25]
target = U_m
hidden = {hidden}
algorithm = lm
file = {model}
"""


class CapReached(Exception):
    """Raised from inside a fit when its clock passes the cap."""


# ----------------------------------------------------------------------------------------------
# Data


class Data:
    """Training and validation rows, raw and standardised with the training rows' statistics."""

    def __init__(self, x, y, xv, yv):
        self.x, self.y, self.xv, self.yv = x, y, xv, yv
        self.x_mean, self.x_std = x.mean(axis=0), x.std(axis=0, ddof=1)
        self.y_mean, self.y_std = y.mean(), y.std(ddof=1)
        self.xs = (x - self.x_mean) / self.x_std
        self.ys = (y - self.y_mean) / self.y_std
        self.xvs = (xv - self.x_mean) / self.x_std
        self.yvs = (yv - self.y_mean) / self.y_std

    def validation_mse(self, prediction_scaled):
        """Raw-unit MSE, (m/s)^2, of standardised predictions of the validation rows."""
        e = np.asarray(prediction_scaled).reshape(-1) - self.yvs
        return float(e @ e) / e.size * self.y_std ** 2


def run_fdi(fdi, *args):
    """Runs our CLI; its output is only shown when it fails."""
    done = subprocess.run([str(fdi), *map(str, args)], capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"mlp_peers.py: `fdi {' '.join(map(str, args))}` failed:\n"
                 f"{done.stdout}{done.stderr}")


def read_csv(path):
    """The columns of a CSV file with a header row, by name."""
    with open(path) as f:
        header = f.readline().strip().split(",")
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: values[:, i] for i, name in enumerate(header)}


def assemble(paths):
    """Training and validation rows of the recordings, as chain::TrainingData::Assemble
    builds them."""
    parts = {"x": [], "y": [], "xv": [], "yv": []}
    for path in paths:
        c = read_csv(path)
        n = len(c["U_m"])
        k = np.arange(DELAY, n)
        x = np.column_stack([c["theta_m"][k], c["Y_m"][k], c["U_m"][k - DELAY]])
        y = c["U_m"][k]
        n_valid = math.floor(VALIDATION_FRACTION * (n - DELAY))
        train = k < n - n_valid
        parts["x"].append(x[train])
        parts["y"].append(y[train])
        parts["xv"].append(x[~train])
        parts["yv"].append(y[~train])
    return Data(*(np.concatenate(parts[key]) for key in ("x", "y", "xv", "yv")))


# ----------------------------------------------------------------------------------------------
# Networks in numpy. A parameter vector is packed as sklearn packs it: W1 (3 x 10, inputs by
# neurons), W2 (10 x 1), b1 (10), b2 (1).


def unpack(theta, n_in=3):
    a, b, c = n_in * HIDDEN, n_in * HIDDEN + HIDDEN, n_in * HIDDEN + 2 * HIDDEN
    return theta[:a].reshape(n_in, HIDDEN), theta[a:b].reshape(HIDDEN, 1), theta[b:c], theta[c:]


def forward(theta, x):
    w1, w2, b1, b2 = unpack(theta)
    return (np.tanh(x @ w1 + b1) @ w2)[:, 0] + b2


def uniform_init(seed):
    """Weights and biases uniform in +-1/sqrt(fan_in) (torch's default), numpy-seeded."""
    rng = np.random.default_rng(seed)
    r1, r2 = 1 / math.sqrt(3), 1 / math.sqrt(HIDDEN)
    return np.concatenate([rng.uniform(-r1, r1, 3 * HIDDEN), rng.uniform(-r2, r2, HIDDEN),
                           rng.uniform(-r1, r1, HIDDEN), rng.uniform(-r2, r2, 1)])


def model_file_mse(model, x, y):
    """Raw-unit MSE on (x, y) of our JSON model file, evaluated in numpy."""
    z = (x - np.array(model["input_offset"])) * np.array(model["input_scale"])
    for layer in model["layers"]:
        z = z @ np.array(layer["weights"]).T + np.array(layer["bias"])
        if layer["activation"] == "tanh":
            z = np.tanh(z)
        elif layer["activation"] != "identity":
            sys.exit(f"mlp_peers.py: unexpected activation {layer['activation']!r}")
    out = z[:, 0] * model["output_scale"][0] + model["output_offset"][0]
    return float(np.mean((out - y) ** 2))


_MASK = (1 << 64) - 1


def _splitmix(state):
    state = (state + 0x9E3779B97F4A7C15) & _MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return state, z ^ (z >> 31)


def ours_initial_weights(seed, restart=0):
    """The initial weights of our restart `restart` (train.cpp RestartSeed, Network::Initialize):
    [(W, b)] per layer, W neurons x inputs."""
    z = (seed * 0x9E3779B97F4A7C15 + restart + 1) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    state = z ^ (z >> 31)
    layers = []
    for fan_in, neurons in ((3, HIDDEN), (HIDDEN, 1)):
        r = 1 / math.sqrt(fan_in)
        w, b = np.empty((neurons, fan_in)), np.empty(neurons)
        for j in range(neurons):
            for i in range(fan_in + 1):
                state, bits = _splitmix(state)
                value = r * ((bits >> 11) * 2.0 ** -52 - 1.0)
                if i < fan_in:
                    w[j, i] = value
                else:
                    b[j] = value
        layers.append((w, b))
    return layers


# ----------------------------------------------------------------------------------------------
# Traces


class Trace:
    """(seconds on the fit's clock, validation MSE) pairs; recording is kept off the clock."""

    def __init__(self, data, cap):
        self.data, self.cap = data, cap
        self.points = []
        self._best_loss = math.inf
        self._excluded = 0.0
        self._start = time.perf_counter()

    def elapsed(self):
        return time.perf_counter() - self._start - self._excluded

    def record(self, predict_validation):
        """Records the validation MSE of the current weights; raises CapReached past the cap."""
        t = self.elapsed()
        started = time.perf_counter()
        self.points.append((t, self.data.validation_mse(predict_validation())))
        self._excluded += time.perf_counter() - started
        if t >= self.cap:
            raise CapReached

    def offer(self, loss, predict_validation):
        """Records an evaluated point if its training loss is below every one before."""
        if loss < self._best_loss:
            self._best_loss = loss
            self.record(predict_validation)
        elif self.elapsed() >= self.cap:
            raise CapReached


def run_traced(fit, data, cap):
    """Runs fit(trace) until it returns or the cap is reached; returns the trace's points."""
    trace = Trace(data, cap)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            fit(trace)
        except CapReached:
            pass
    return trace.points


# ----------------------------------------------------------------------------------------------
# The methods: each returns the trace of one seed.


def fit_ours_lm(fdi, config, folder, seed, cap):
    model = folder / f"lm_{seed}.json"
    run_fdi(fdi, "train", config, "--set", f"train.seed={seed}",
            "--set", f"model.speed.file={model}", "--set", f"model.speed.time_limit={cap}")
    history = json.loads(model.read_text())["training"]["history"]
    return [(seconds, validation) for _, _, seconds, _, validation in history]


def fit_scipy_lm(data, seed, cap):
    x, y, n = data.xs, data.ys, len(data.ys)

    def fit(trace):
        def residuals(theta):
            r = forward(theta, x) - y
            trace.offer(float(r @ r), lambda: forward(theta, data.xvs))
            return r

        def jacobian(theta):
            w1, w2, b1, _ = unpack(theta)
            h = np.tanh(x @ w1 + b1)
            s = (1 - h * h) * w2[:, 0]              # d out / d (neuron's input sum)
            j = np.empty((n, theta.size))
            j[:, :3 * HIDDEN] = (x[:, :, None] * s[:, None, :]).reshape(n, 3 * HIDDEN)
            j[:, 3 * HIDDEN:4 * HIDDEN] = h
            j[:, 4 * HIDDEN:5 * HIDDEN] = s
            j[:, 5 * HIDDEN] = 1.0
            return j

        scipy.optimize.least_squares(residuals, uniform_init(seed), jac=jacobian, method="lm",
                                     max_nfev=10 ** 7)

    return run_traced(fit, data, cap)


class _TracedLbfgsMLP(MLPRegressor):
    """MLPRegressor whose L-BFGS objective offers every evaluated point to self.trace."""

    def _loss_grad_lbfgs(self, packed_coef_inter, X, y, *buffers):
        loss, grad = super()._loss_grad_lbfgs(packed_coef_inter, X, y, *buffers)
        self.trace.offer(loss, lambda: forward(packed_coef_inter, self.validation_x))
        return loss, grad


def fit_sklearn_lbfgs(data, seed, cap):
    def fit(trace):
        model = _TracedLbfgsMLP(hidden_layer_sizes=(HIDDEN,), activation="tanh", solver="lbfgs",
                                alpha=0.0, tol=0.0, max_iter=10 ** 7, max_fun=10 ** 7,
                                random_state=seed)
        model.trace, model.validation_x = trace, data.xvs
        model.fit(data.xs, data.ys)

    return run_traced(fit, data, cap)


def fit_sklearn_adam(data, seed, cap):
    def fit(trace):
        model = MLPRegressor(hidden_layer_sizes=(HIDDEN,), activation="tanh", solver="adam",
                             alpha=0.0, batch_size=32, learning_rate_init=1e-3,
                             early_stopping=False, random_state=np.random.RandomState(seed))
        while True:
            model.partial_fit(data.xs, data.ys)
            trace.record(lambda: model.predict(data.xvs))

    return run_traced(fit, data, cap)


def torch_net(seed):
    torch.manual_seed(seed)
    return torch.nn.Sequential(torch.nn.Linear(3, HIDDEN), torch.nn.Tanh(),
                               torch.nn.Linear(HIDDEN, 1)).double()


def torch_predictor(net, x):
    def predict():
        with torch.no_grad():
            return net(x).numpy()
    return predict


def fit_torch_lbfgs(data, seed, cap):
    net = torch_net(seed)
    x, y = torch.from_numpy(data.xs), torch.from_numpy(data.ys).reshape(-1, 1)
    predict = torch_predictor(net, torch.from_numpy(data.xvs))

    def fit(trace):
        optimiser = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=10 ** 7,
                                      line_search_fn="strong_wolfe")

        def closure():
            optimiser.zero_grad()
            loss = torch.nn.functional.mse_loss(net(x), y)
            loss.backward()
            trace.offer(loss.item(), predict)
            return loss

        optimiser.step(closure)

    return run_traced(fit, data, cap)


def fit_torch_adam(data, seed, cap):
    net = torch_net(seed)
    x, y = torch.from_numpy(data.xs), torch.from_numpy(data.ys).reshape(-1, 1)
    predict = torch_predictor(net, torch.from_numpy(data.xvs))
    generator = torch.Generator().manual_seed(seed)

    def fit(trace):
        optimiser = torch.optim.Adam(net.parameters(), lr=1e-3)
        while True:
            order = torch.randperm(len(y), generator=generator)
            for batch in order.split(32):
                optimiser.zero_grad()
                loss = 0.5 * torch.nn.functional.mse_loss(net(x[batch]), y[batch])
                loss.backward()
                optimiser.step()
            trace.record(predict)

    return run_traced(fit, data, cap)


# ----------------------------------------------------------------------------------------------
# BPEA per epoch


def bpea_ours(fdi, config, folder, eta):
    """Our BPEA, BPEA_REPEATS runs of BPEA_EPOCHS epochs: per-epoch seconds of each run, and the
    training MSE after each epoch (the same in every run)."""
    model = folder / "bpea.json"
    per_epoch, train_mse = [], None
    for _ in range(BPEA_REPEATS):
        run_fdi(fdi, "train", config, "--set", f"model.speed.file={model}",
                "--set", "model.speed.algorithm=bpea", "--set", f"model.speed.eta={eta}",
                "--set", f"model.speed.epochs={BPEA_EPOCHS}", "--set", "model.speed.restarts=1")
        training = json.loads(model.read_text())["training"]
        if training["epochs"] != BPEA_EPOCHS:
            sys.exit(f"mlp_peers.py: our BPEA stopped after {training['epochs']} epochs "
                     f"({training['stop_reason']}), not {BPEA_EPOCHS}")
        per_epoch.append(training["update_seconds"] / BPEA_EPOCHS)
        train_mse = [row[3] for row in training["history"]]
    return per_epoch, train_mse


def bpea_torch(data, eta):
    """Per-sample SGD in torch from our initial weights (seed 1, restart 0): seconds of each of
    BPEA_EPOCHS epochs and the training MSE after each."""
    net = torch_net(1)
    with torch.no_grad():
        for linear, (w, b) in zip((net[0], net[2]), ours_initial_weights(1)):
            linear.weight.copy_(torch.from_numpy(w))
            linear.bias.copy_(torch.from_numpy(b))
    x, y = torch.from_numpy(data.xs), torch.from_numpy(data.ys).reshape(-1, 1)
    samples = list(zip(x.unbind(0), y.unbind(0)))
    optimiser = torch.optim.SGD(net.parameters(), lr=eta)
    seconds, train_mse = [], []
    for _ in range(BPEA_EPOCHS):
        started = time.perf_counter()
        for xk, yk in samples:
            optimiser.zero_grad()
            loss = 0.5 * ((net(xk) - yk) ** 2).sum()
            loss.backward()
            optimiser.step()
        seconds.append(time.perf_counter() - started)
        with torch.no_grad():
            train_mse.append(float(((net(x) - y) ** 2).mean()) * data.y_std ** 2)
    return seconds, train_mse


def bpea_comparison(fdi, config, folder, data):
    """Both BPEA measurements with our default eta, and their medians and ratio."""
    eta = eta_default(fdi)
    ours_seconds, ours_mse = bpea_ours(fdi, config, folder, eta)
    torch_seconds, torch_mse = bpea_torch(data, eta)
    bpea = {"eta": eta, "samples": len(data.y),
            "ours_seconds_per_run": ours_seconds, "torch_seconds_per_epoch": torch_seconds,
            "ours_seconds": statistics.median(ours_seconds),
            "torch_seconds": statistics.median(torch_seconds),
            "ours_train_mse": ours_mse, "torch_train_mse": torch_mse,
            "train_mse_difference": max(abs(a - b) / b for a, b in zip(ours_mse, torch_mse))}
    bpea["speedup"] = bpea["torch_seconds"] / bpea["ours_seconds"]
    return bpea


# ----------------------------------------------------------------------------------------------
# Summary


def time_to_goal(trace, goal, cap):
    return next((t for t, v in trace if v <= goal and t <= cap), math.inf)


def summarise(traces, goal, cap):
    """Per method: hits, median time to the goal, median best validation MSE, per-seed figures."""
    summary = {}
    for method, per_seed in traces.items():
        times = [time_to_goal(trace, goal, cap) for trace in per_seed]
        bests = [min((v for _, v in trace), default=math.inf) for trace in per_seed]
        summary[method] = {
            "hits": sum(t < math.inf for t in times),
            "median_time_to_goal": statistics.median(times),
            "median_best_validation_mse": statistics.median(bests),
            "time_to_goal": times,
            "best_validation_mse": bests,
            "seconds_run": [trace[-1][0] if trace else 0.0 for trace in per_seed],
        }
    return summary


def seconds_text(t):
    return "miss" if t == math.inf else f"{t:.3g} s"


def print_report(summary, seeds, best, goal, cap, bpea):
    ours = summary[OURS]["median_time_to_goal"]
    print(f"\nbest validation MSE {best:.6g} (m/s)^2 = {best / SIGMA_U2:.3f} sigma_U^2; "
          f"goal = {GOAL_FACTOR} * best = {goal:.6g} (m/s)^2; cap {cap:g} s per fit\n")
    print("| method | seeds reaching the goal | median time to goal | "
          "median best val MSE, (m/s)^2 (/ sigma_U^2) | median time / ours |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for method, s in summary.items():
        t = s["median_time_to_goal"]
        if t == math.inf:
            ratio = "miss"
        elif ours == math.inf:
            ratio = "-"  # ours misses: no ratio
        else:
            ratio = f"{t / ours:.1f}"
        mse = s["median_best_validation_mse"]
        print(f"| {method} | {s['hits']}/{seeds} | {seconds_text(t)} | "
              f"{mse:.5f} ({mse / SIGMA_U2:.2f}) | {ratio} |")
    b = bpea
    print(f"\nBPEA per epoch ({BPEA_EPOCHS} epochs of {b['samples']} samples, eta {b['eta']:g}): "
          f"ours {b['ours_seconds'] * 1e3:.3g} ms (median of {BPEA_REPEATS} runs), torch "
          f"{b['torch_seconds']:.3g} s (median of {BPEA_EPOCHS} epochs): ours {b['speedup']:.0f} "
          f"times faster")
    print("training MSE after each epoch, (m/s)^2: ours "
          + " ".join(f"{v:.8g}" for v in b["ours_train_mse"]) + "; torch "
          + " ".join(f"{v:.8g}" for v in b["torch_train_mse"])
          + f" (largest relative difference {b['train_mse_difference']:.1e})")


def judge(summary, bpea):
    """The issue's goals as [(text, met)], our LM's speed-up over the best peer (0 when ours
    misses) and that peer's name."""
    ours = summary[OURS]
    peer, peer_time = min(((m, summary[m]["median_time_to_goal"]) for m in PEERS),
                          key=lambda item: item[1])
    ours_time = ours["median_time_to_goal"]
    speedup = 0.0 if ours_time == math.inf else peer_time / ours_time
    if ours_time == math.inf and peer_time == math.inf:
        speed_text = "ours and every peer miss the goal at the median"
    elif ours_time == math.inf:
        speed_text = f"ours misses the goal; best peer {peer}, {seconds_text(peer_time)}"
    elif peer_time == math.inf:
        speed_text = "every peer misses the goal"
    else:
        speed_text = f"best peer {peer}: {speedup:.1f} times"
    return [
        (f"our LM at least {LM_SPEEDUP_TARGET:g} times faster to the goal than the best peer "
         f"({speed_text})", speedup >= LM_SPEEDUP_TARGET),
        (f"our LM reaches the goal on at least {LM_HITS_TARGET} of 10 seeds ({ours['hits']} of "
         f"{len(ours['time_to_goal'])})",
         ours["hits"] >= LM_HITS_TARGET * len(ours["time_to_goal"]) / 10),
        (f"our BPEA at least {BPEA_SPEEDUP_TARGET:g} times faster per epoch than torch "
         f"({bpea['speedup']:.0f} times)", bpea["speedup"] >= BPEA_SPEEDUP_TARGET),
    ], speedup, peer


# ----------------------------------------------------------------------------------------------


def without_infinities(value):
    """The value with every infinite float replaced by None (JSON has no infinity)."""
    if isinstance(value, dict):
        return {k: without_infinities(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [without_infinities(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return None
    return value


def cpu_name():
    """The CPU's model name (Linux), else the machine type."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def find_fdi(path):
    fdi = Path(path) if path else REPO / "build" / "ci" / "framework" / "fdi"
    if not fdi.is_file():
        sys.exit(f"mlp_peers.py: the fdi CLI is not at {fdi}. Build it (Release) with\n"
                 f"  cd {REPO} && cmake --preset ci && cmake --build --preset ci\n"
                 "or pass --fdi PATH.")
    return fdi


def eta_default(fdi):
    """The mlp plugin's default eta, from `fdi plugins mlp`."""
    text = subprocess.run([str(fdi), "plugins", "mlp"], capture_output=True, text=True).stdout
    for line in text.splitlines():
        cells = [c.strip() for c in line.split("|")]
        if len(cells) > 3 and cells[1] == "eta":
            return float(cells[3])
    sys.exit("mlp_peers.py: `fdi plugins mlp` lists no eta")


def check_consistency(data, model_path):
    """Our saved network on the script's validation rows must give our report's validation MSE,
    and its scaling must be the script's: then both sides train on the same rows."""
    model = json.loads(model_path.read_text())
    ours = model["training"]["validation_mse"]
    here = model_file_mse(model, data.xv, data.yv)
    scaling = max(np.max(np.abs(np.array(model["input_offset"]) - data.x_mean) / data.x_std),
                  np.max(np.abs(1 / np.array(model["input_scale"]) / data.x_std - 1)),
                  abs(model["output_offset"][0] - data.y_mean) / data.y_std,
                  abs(model["output_scale"][0] / data.y_std - 1))
    relative = abs(here - ours) / ours
    print(f"consistency: validation MSE of our model file in numpy {here:.12g}, in its report "
          f"{ours:.12g} (relative difference {relative:.1e}); scaling differs by {scaling:.1e}",
          file=sys.stderr)
    if relative > 1e-9 or scaling > 1e-12:
        sys.exit("mlp_peers.py: our network does not reproduce on the script's rows: the two "
                 "sides do not use the same data")
    return {"numpy_validation_mse": here, "report_validation_mse": ours,
            "relative_difference": relative, "scaling_difference": scaling}


def run_methods(fdi, config, folder, data, seeds, cap):
    """Every method's trace for every seed, and the consistency check of our last model."""
    fits = {
        OURS: lambda s: fit_ours_lm(fdi, config, folder, s, cap),
        "scipy LM": lambda s: fit_scipy_lm(data, s, cap),
        "sklearn L-BFGS": lambda s: fit_sklearn_lbfgs(data, s, cap),
        "sklearn Adam": lambda s: fit_sklearn_adam(data, s, cap),
        "torch L-BFGS": lambda s: fit_torch_lbfgs(data, s, cap),
        "torch Adam": lambda s: fit_torch_adam(data, s, cap),
    }
    traces, consistency = {}, None
    for method, fit in fits.items():
        traces[method] = []
        for seed in seeds:
            trace = fit(seed)
            traces[method].append(trace)
            print(f"  {method:15} seed {seed:2}: {len(trace):5} points, {trace[-1][0]:7.3f} s, "
                  f"best validation MSE {min(v for _, v in trace):.6g}", file=sys.stderr)
        if method == OURS:
            consistency = check_consistency(data, folder / f"lm_{seeds[-1]}.json")
    return traces, consistency


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fdi", help="the fdi CLI (default: build/ci/framework/fdi)")
    parser.add_argument("--seeds", type=int, default=10, help="seeds per method (default 10)")
    parser.add_argument("--cap", type=float, default=15.0,
                        help="seconds of fit time per method and seed (default 15)")
    parser.add_argument("--json", help="write every figure to this JSON file")
    args = parser.parse_args()
    fdi = find_fdi(args.fdi)
    torch.set_num_threads(1)
    seeds = range(1, args.seeds + 1)
    expected = args.seeds * (len(PEERS) * args.cap + 2) + 30
    print(f"mlp_peers.py: {len(PEERS) + 1} methods x {args.seeds} seeds, cap {args.cap:g} s per "
          f"fit: expect up to about {expected / 60:.0f} min (many peer fits run to the cap)",
          file=sys.stderr)

    with tempfile.TemporaryDirectory(prefix="mlp_peers_") as tmp:
        folder = Path(tmp)
        comb, sep = folder / "comb.csv", folder / "sep.csv"
        run_fdi(fdi, "simulate", SHIP / "paper_train_combinator.ini", "-o", comb, "--seed", 1)
        run_fdi(fdi, "simulate", SHIP / "paper_train_separate.ini", "-o", sep, "--seed", 2)
        data = assemble([comb, sep])
        print(f"data: {len(data.y)} training rows, {len(data.yv)} validation rows",
              file=sys.stderr)
        config = folder / "chain.ini"
        config.write_text(CHAIN_INI.format(comb=comb, sep=sep, hidden=HIDDEN,
                                           model=folder / "speed.json"))

        traces, consistency = run_methods(fdi, config, folder, data, seeds, args.cap)
        bpea = bpea_comparison(fdi, config, folder, data)

    best = min(v for per_seed in traces.values() for trace in per_seed for _, v in trace)
    goal = GOAL_FACTOR * best
    summary = summarise(traces, goal, args.cap)
    print_report(summary, args.seeds, best, goal, args.cap, bpea)
    goals, speedup, peer = judge(summary, bpea)
    print()
    for text, met in goals:
        print(f"- {'met' if met else 'NOT met'}: {text}")

    if args.json:
        result = {
            "machine": {"cpu": cpu_name(), "cpus": os.cpu_count(),
                        "python": platform.python_version(), "numpy": np.__version__,
                        "scipy": scipy.__version__, "sklearn": sklearn.__version__,
                        "torch": torch.__version__, "fdi": str(fdi)},
            "seeds": args.seeds, "cap_seconds": args.cap,
            "rows": {"training": len(data.y), "validation": len(data.yv)},
            "consistency": consistency, "best_validation_mse": best, "goal": goal,
            "sigma_u2": SIGMA_U2, "summary": summary, "bpea": bpea,
            "best_peer": peer, "lm_speedup_over_best_peer": speedup,
            "goals": [{"goal": text, "met": met} for text, met in goals],
            "traces": traces,
        }
        Path(args.json).write_text(json.dumps(without_infinities(result), indent=1) + "\n")


if __name__ == "__main__":
    main()
