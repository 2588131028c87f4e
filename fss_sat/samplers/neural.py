"""The seed paper's neural baseline gamma(psi), in torch, and its composition with constrained samplers.

`NeuralSampler` is a small residual MLP over the estimator's log-odds, trained on ground truth
(the paper's "nn"). `loss="bce"` trains it feature by feature; `loss="constrained"` trains it
through the domain's constraints with the exact constrained log-likelihood

    log P(y | psi, valid) = s(y) - logsumexp_{x reachable} s(x),   s(x) = sum_i x_i * out_i,

a log-sum-exp over the reachable-state bit matrix (the semantic-loss / semantic probabilistic
layer idea, made exact for planning states). `Pipeline(NeuralSampler(...), MaxSatSampler(...))`
feeds gamma's outputs to a constrained sampler: the paper's "nn + cooc" and our "nn + maxsat".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.features import check_prob_matrix
from fss_sat.samplers.base import Sampler, bernoulli, logit


def _torch():
    try:
        import torch
    except ImportError:  # pragma: no cover - torch is an optional extra
        raise InputError("the neural sampler needs torch: pip install 'fss_sat[torch]'") from None
    return torch


@dataclass(frozen=True, slots=True)
class NeuralConfig:
    """Training settings. `loss` is `bce` or `constrained`; early stopping watches the
    validation loss over `patience` epochs on a `val_fraction` split."""

    hidden: int = 128
    layers: int = 2
    epochs: int = 300
    lr: float = 3e-3
    weight_decay: float = 1e-4
    batch_size: int = 256
    val_fraction: float = 0.2
    patience: int = 25
    seed: int = 0
    loss: str = "bce"
    max_states: int = 200_000
    device: str = "cpu"


def build_mlp(n_features: int, cfg: NeuralConfig):
    """Residual MLP on log-odds: out = x + f(x), so an untrained net starts near the estimator."""
    torch = _torch()
    nn = torch.nn

    class ResidualMLP(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            dims = [n_features] + [cfg.hidden] * cfg.layers
            blocks: list[Any] = []
            for a, b in zip(dims[:-1], dims[1:]):
                blocks += [nn.Linear(a, b), nn.ReLU()]
            blocks.append(nn.Linear(dims[-1], n_features))
            self.body = nn.Sequential(*blocks)
            nn.init.zeros_(self.body[-1].weight)
            nn.init.zeros_(self.body[-1].bias)

        def forward(self, x):
            return x + self.body(x)

    return ResidualMLP()


def train_early_stopping(net, opt, loss_fn, X, T, train_idx: np.ndarray, val_idx: np.ndarray, cfg: Any, gen) -> list[float]:
    """Mini-batch training of `net` on rows `train_idx` of `X`, `T`, shuffled by `gen` each epoch,
    for at most `cfg.epochs` epochs (`cfg.batch_size` rows a step), stopping once the loss on rows
    `val_idx` has not improved for `cfg.patience` epochs; `net` ends with its best epoch's weights,
    in eval mode. Returns the validation loss per epoch. Shared by `NeuralSampler` and the learned
    image estimator (`fss_sat.scenes.learned`)."""
    torch = _torch()
    best, best_state, since = float("inf"), None, 0
    history: list[float] = []
    for _epoch in range(cfg.epochs):
        net.train()
        order = train_idx[torch.randperm(len(train_idx), generator=gen).numpy()]
        for lo in range(0, len(order), cfg.batch_size):
            idx = order[lo : lo + cfg.batch_size]
            opt.zero_grad()
            loss = loss_fn(net(X[idx]), T[idx])
            loss.backward()
            opt.step()
        net.eval()
        with torch.no_grad():
            v = float(loss_fn(net(X[val_idx]), T[val_idx]))
        history.append(v)
        if v < best - 1e-6:
            best, since = v, 0
            best_state = {k: t.detach().clone() for k, t in net.state_dict().items()}
        else:
            since += 1
            if since >= cfg.patience:
                break
    if best_state is not None:
        net.load_state_dict(best_state)
    net.eval()
    return history


class ConstrainedLogLikelihood:
    """Exact `log P(y | logits, valid)` over a reachable-state bit matrix, batched and differentiable.

    `states` is bool S x F. Calling it with logits (B x F tensor) and targets (B x F) returns B
    log-likelihoods; targets must be valid states for the value to be a log-probability.
    """

    def __init__(self, states: np.ndarray, device: str = "cpu") -> None:
        torch = _torch()
        self.M = torch.as_tensor(np.asarray(states, dtype=np.float32), device=device)

    def log_partition(self, logits):
        torch = _torch()
        return torch.logsumexp(logits @ self.M.T, dim=1)

    def __call__(self, logits, targets):
        return (logits * targets).sum(dim=1) - self.log_partition(logits)


#: `NeuralSampler`'s default `config` (immutable, so one instance serves every sampler)
DEFAULT_CONFIG = NeuralConfig()


class NeuralSampler(Sampler):
    """gamma(psi) in [0, 1]^F: a small MLP trained on ground truth. `fit(P_train, Y_train)`.

    `config` is stored unchanged (None: the defaults). `**overrides` (`NeuralSampler(task,
    epochs=50)`) is a shorthand folded into `config` here, so `get_params` reports the merged
    `config` and a clone rebuilds the same sampler from it; an unknown field name raises
    `InputError` at once. `config_` is the configuration the fitted net was trained with.
    """

    requires_data = True

    def __init__(
        self, task: Task, *, threshold: float = 0.5, config: NeuralConfig | None = DEFAULT_CONFIG, **overrides: Any
    ) -> None:
        super().__init__(task, threshold=threshold)
        if not overrides:
            self.config = config
            return
        try:
            self.config = replace(config or NeuralConfig(), **overrides)
        except TypeError as exc:
            raise InputError(f"NeuralSampler: {exc}") from None

    # ------------------------------------------------------------ training
    def fit(self, P_train: np.ndarray | None = None, Y_train: np.ndarray | None = None) -> NeuralSampler:  # type: ignore[override]
        torch = _torch()
        self._validate_params()
        cfg = self.config if self.config is not None else DEFAULT_CONFIG
        if not isinstance(cfg, NeuralConfig):
            raise InputError(f"NeuralSampler: config must be a NeuralConfig, got {cfg!r}")
        if P_train is None or Y_train is None:
            raise InputError("NeuralSampler.fit needs P_train (N x F probabilities) and Y_train (N x F states)")
        if cfg.loss not in ("bce", "constrained"):
            raise InputError(f"unknown loss '{cfg.loss}': use bce or constrained")
        P = check_prob_matrix(self.task, P_train)
        Y = np.asarray(Y_train, dtype=bool)
        if Y.shape != P.shape:
            raise InputError(f"Y_train has shape {Y.shape}, P_train has {P.shape}")
        if len(P) < 5:
            raise InputError(f"NeuralSampler needs at least 5 training frames, got {len(P)}")
        gen = torch.Generator().manual_seed(cfg.seed)
        torch.manual_seed(cfg.seed)
        perm = torch.randperm(len(P), generator=gen).numpy()
        n_val = max(1, int(round(cfg.val_fraction * len(P))))
        val, tr = perm[:n_val], perm[n_val:]
        X = torch.as_tensor(logit(P), dtype=torch.float32, device=cfg.device)
        T = torch.as_tensor(Y, dtype=torch.float32, device=cfg.device)
        net = build_mlp(self.task.n_features, cfg).to(cfg.device)
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        loss_fn = self._loss(cfg)
        history = train_early_stopping(net, opt, loss_fn, X, T, tr, val, cfg, gen)
        self.config_ = cfg
        self.net_ = net
        self.history_ = history
        self.epochs_run_ = len(history)
        self.fitted_ = True
        return self

    def _loss(self, cfg: NeuralConfig):
        torch = _torch()
        if cfg.loss == "bce":
            bce = torch.nn.BCEWithLogitsLoss()
            return lambda out, y: bce(out, y)
        from fss_sat.statespace import StateSpace

        space = StateSpace.build(self.task, max_states=cfg.max_states)
        cll = ConstrainedLogLikelihood(space.bit_matrix(), device=cfg.device)
        return lambda out, y: -cll(out, y).mean()

    # ------------------------------------------------------------ inference
    def logits(self, P: np.ndarray) -> np.ndarray:
        torch = _torch()
        arr = self._check(P)
        with torch.no_grad():
            x = torch.as_tensor(logit(arr), dtype=torch.float32, device=self.config_.device)
            return self.net_(x).double().cpu().numpy()

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        from scipy.special import expit

        return expit(self.logits(P))

    def predict(self, P: np.ndarray) -> np.ndarray:
        return self.predict_proba(P) >= self.threshold

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        """Independent Bernoulli draws from gamma's outputs (unconstrained, as `ThresholdSampler`). Bool (N, n, F)."""
        arr, n, rng = self._check_sample(P, n, random_state)
        return bernoulli(self.predict_proba(arr), n, rng)

    # ------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> None:
        """`torch.save` of the state dict, the config and the feature names."""
        torch = _torch()
        self._ensure_fitted()
        torch.save(
            {"state_dict": self.net_.state_dict(), "config": asdict(self.config_), "features": list(self.task.features),
             "threshold": self.threshold},
            str(path),
        )

    @classmethod
    def load(cls, task: Task, path: str | Path) -> NeuralSampler:
        torch = _torch()
        p = Path(path)
        if not p.is_file():
            raise InputError(f"{path}: model file not found")
        blob = torch.load(str(p), map_location="cpu", weights_only=True)
        if tuple(blob["features"]) != task.features:
            raise InputError(f"{path}: model was trained on other features than {task.name}")
        cfg = NeuralConfig(**blob["config"])
        out = cls(task, threshold=blob["threshold"], config=replace(cfg, device="cpu"))
        net = build_mlp(task.n_features, cfg)
        net.load_state_dict(blob["state_dict"])
        net.eval()
        out.config_ = out.config
        out.net_ = net
        out.fitted_ = True
        return out


@dataclass
class Pipeline:
    """gamma followed by a sampler: `second` runs on `first.predict_proba(P)`.

    `fit(P, Y)` trains `first` on (P, Y) and fits `second` on the ground-truth states Y when it
    learns from states (greedy co-occurrence), else with its defaults.
    """

    first: NeuralSampler
    second: Sampler
    fit_second_on_states: bool = field(default=True)

    @property
    def task(self) -> Task:
        return self.first.task

    @property
    def threshold(self) -> float:
        """The threshold of the constrained sampler (gamma's outputs are probabilities)."""
        return self.second.threshold

    @threshold.setter
    def threshold(self, t: float) -> None:
        self.second.threshold = t

    @property
    def result_(self):
        """The constrained sampler's per-frame solver facts of the last `predict` (or None)."""
        return getattr(self.second, "result_", None)

    def fit(self, P_train: np.ndarray, Y_train: np.ndarray) -> Pipeline:
        from fss_sat.samplers.greedy import GreedyCoocSampler

        self.first.fit(P_train, Y_train)
        if isinstance(self.second, GreedyCoocSampler) and self.fit_second_on_states:
            self.second.fit(np.asarray(Y_train, dtype=bool))
        elif not hasattr(self.second, "fitted_"):
            self.second.fit()
        return self

    def predict(self, P: np.ndarray) -> np.ndarray:
        return self.second.predict(self.first.predict_proba(P))

    def predict_proba(self, P: np.ndarray) -> np.ndarray:
        return self.second.predict_proba(self.first.predict_proba(P))

    def sample(self, P: np.ndarray, n: int = 1, random_state: Any = None) -> np.ndarray:
        return self.second.sample(self.first.predict_proba(P), n, random_state)

    def __call__(self, probs: dict[str, float | None], *, missing: str = "error") -> dict[str, bool]:
        """The dict drop-in form, as `Sampler.__call__`."""
        from fss_sat.samplers.base import predict_dict

        return predict_dict(self, probs, missing=missing)
