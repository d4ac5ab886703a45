"""peic.GaussianProcess: peic's GP regression (exact, subset of data, VFE) as a scikit-learn estimator.

    from peic import GaussianProcess
    gp = GaussianProcess(sparse="vfe", n_basis=64).fit(X, y)
    mean, std = gp.predict(Xq, return_std=True)
    gp.score(Xq, yq); gp.log_marginal_likelihood(); gp.get_params(); sklearn.base.clone(gp); pickle.dumps(gp)

One independent GP per target column, squared-exponential ARD kernel
k(x, x') = signal_var exp(-1/2 sum_i (x_i - x'_i)^2 / l_i^2) plus noise_var on the training
diagonal, zero prior mean (unless normalize includes "targets"), eq. (14) of Han & Yi. With
optimize (the default) the hyperparameters are fitted by Ceres on the log marginal likelihood
(restarts starts; the given lengthscales / signal_var / noise_var are the first start); with
optimize=False they are used as given. predict's std and cov are those of the latent function,
without noise_var: what scikit-learn's GaussianProcessRegressor gives with the noise as alpha.

The fitted model is ``model_`` (a peic.GpModel: ``model_.save(path)`` gives the .gpm file the
controller loads, ``model_.export_header`` the C++ header).
"""
import numbers

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from . import _peic

SPARSE = ("none", "sod", "vfe")
NORMALIZE = ("none", "inputs", "targets", "both")


class GaussianProcess(RegressorMixin, BaseEstimator):
    """peic's GP regression as a scikit-learn estimator (see the module's text).

    :param sparse: "none" (exact), "sod" (a subset of n_basis training points) or "vfe" (Titsias'
        variational free energy with n_basis inducing points, or the given ``inducing``).
    :param n_basis: M for sod / vfe (at most the number of training rows: fewer rows use them all).
    :param lengthscales: the kernel's lengthscales (one per input, or one for all).
    :param signal_var: its signal variance.
    :param noise_var: its noise variance. These three are the optimizer's first start, or with
        optimize=False the model's.
    :param optimize: fit the hyperparameters (True) or use them as given (False: all three needed).
    :param restarts: optimizer starts per output.
    :param normalize: "none", "inputs", "targets" or "both": optimize in standardized units.
    :param max_iter: L-BFGS iterations per start.
    :param hyperopt_subset: sod / vfe: the hyperparameters are first fitted as an exact GP on a random
        subset of this many rows.
    :param inducing: vfe's inducing inputs (M x n_features), e.g. fitted by another tool.
    :param random_state: seed of the restarts and of the subsets (int, or None for 1).
    """

    def __init__(self, sparse="none", n_basis=256, lengthscales=None, signal_var=None, noise_var=None,
                 optimize=True, restarts=3, normalize="none", max_iter=300, hyperopt_subset=512, inducing=None,
                 random_state=1):
        self.sparse = sparse
        self.n_basis = n_basis
        self.lengthscales = lengthscales
        self.signal_var = signal_var
        self.noise_var = noise_var
        self.optimize = optimize
        self.restarts = restarts
        self.normalize = normalize
        self.max_iter = max_iter
        self.hyperopt_subset = hyperopt_subset
        self.inducing = inducing
        self.random_state = random_state

    def _more_tags(self):
        return {"multioutput": True, "requires_y": True}

    def _hyper(self, n_features, n_outputs):
        given = [v is not None for v in (self.lengthscales, self.signal_var, self.noise_var)]
        if not any(given):
            if not self.optimize:
                raise ValueError("optimize=False needs lengthscales, signal_var and noise_var")
            return None
        if not all(given):
            raise ValueError("give lengthscales, signal_var and noise_var together (or none of them)")
        ls = np.broadcast_to(np.asarray(self.lengthscales, dtype=float), (n_features,)).copy()
        return [{"lengthscales": ls, "signal_var": float(self.signal_var), "noise_var": float(self.noise_var)}
                for _ in range(n_outputs)]

    def _seed(self):
        r = self.random_state
        if r is None:
            return 1
        if isinstance(r, numbers.Integral):
            if r < 0:
                raise ValueError(f"random_state must be >= 0, got {r}")
            return int(r)
        return int(r.randint(0, 2**31 - 1))  # a numpy RandomState

    def fit(self, X, y):
        """Fits one GP per column of y (one column if y is 1-D) on the rows of X."""
        if self.sparse not in SPARSE:
            raise ValueError(f"sparse must be one of {', '.join(SPARSE)}, got {self.sparse!r}")
        if self.normalize not in NORMALIZE:
            raise ValueError(f"normalize must be one of {', '.join(NORMALIZE)}, got {self.normalize!r}")
        X, y = self._validate_data(X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        self._y_1d = y.ndim == 1
        Y = np.ascontiguousarray(y.reshape(len(y), -1), dtype=np.float64)
        inducing = None if self.inducing is None else np.ascontiguousarray(self.inducing, dtype=np.float64)
        self.model_ = _peic.fit(np.ascontiguousarray(X), Y, sparse=self.sparse,
                                basis=int(min(self.n_basis, len(X))), restarts=int(self.restarts),
                                hyper=self._hyper(X.shape[1], Y.shape[1]), optimize=bool(self.optimize),
                                normalize=self.normalize, seed=self._seed(), max_iter=int(self.max_iter),
                                hyperopt_subset=int(self.hyperopt_subset), inducing=inducing)
        self.hyper_ = self.model_.hyper
        self.log_marginal_likelihood_value_ = float(sum(self.model_.log_marginal_likelihood))
        return self

    def predict(self, X, return_std=False, return_cov=False):
        """The posterior mean at the rows of X; with return_std also the latent standard deviation,
        with return_cov the latent covariance between the rows (shape (rows, rows), or
        (rows, rows, outputs) for a 2-D y, as scikit-learn's)."""
        if return_std and return_cov:
            raise RuntimeError("At most one of return_std or return_cov can be requested.")
        check_is_fitted(self, "model_")
        X = np.ascontiguousarray(self._validate_data(X, reset=False, dtype=np.float64))
        if return_cov:
            mean, cov = self.model_.predict_cov(X)
            cov = np.moveaxis(cov, 0, -1)  # (rows, rows, outputs)
            return (mean[:, 0], cov[:, :, 0]) if self._y_1d else (mean, cov)
        mean, var = self.model_.predict(X)
        if self._y_1d:
            mean, var = mean[:, 0], var[:, 0]
        return (mean, np.sqrt(var)) if return_std else mean

    def log_marginal_likelihood(self, theta=None, eval_gradient=False):
        """The log marginal likelihood of the fitted hyperparameters (VFE: its bound), summed over
        the outputs. Other hyperparameters (theta) are not evaluated here: fit with them."""
        if theta is not None or eval_gradient:
            raise NotImplementedError("peic.GaussianProcess gives the fitted hyperparameters' log marginal "
                                      "likelihood only: fit with optimize=False and the hyperparameters to evaluate")
        check_is_fitted(self, "model_")
        return self.log_marginal_likelihood_value_
