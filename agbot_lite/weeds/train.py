"""Training the weed classifiers: augmentation, early stopping, learning curves, save/load.

:class:`WeedClassifier` follows scikit-learn's conventions: the constructor holds the
hyper-parameters, :meth:`~WeedClassifier.fit` trains, :meth:`~WeedClassifier.predict` and
:meth:`~WeedClassifier.predict_proba` classify (N, H, W, 3) uint8 RGB images.

Two kinds (§4.2.1):

``"cnn"``
    the end-to-end model-1 (fig. 4.4) trained from random weights at 150x150 on [0, 1]
    pixels with RMSprop (learning rate 1e-4, as the thesis), fresh random augmentations
    every epoch;
``"transfer"``
    EfficientNet-Lite0 pretrained on ImageNet, frozen, with a new linear head.  Because
    the backbone never changes, its output is computed **once** for each training image
    and for ``n_augment`` augmented copies of it; the head then trains on those cached
    1280-d features in a fraction of a second per epoch.  With ``fine_tune_blocks=k`` the
    activations entering the last ``k`` blocks are cached instead, and those blocks train
    with the head.

Augmentation (the thesis's Keras ``ImageDataGenerator`` settings, rewritten with OpenCV):
random rotation, width and height shifts, zoom and horizontal flip, borders reflected;
"rescale" is the division of pixels by 255 in preprocessing.
"""

from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from agbot_lite.vision.checks import (
    Interval,
    check_class_names,
    check_color_image,
    validate_params,
)
from agbot_lite.weeds.models import (
    EfficientNetLite0,
    EndToEndCNN,
    efficientnet_lite0,
    preprocess_batch,
)

FORMAT_VERSION = 1
KINDS = ("cnn", "transfer")


# ----------------------------------------------------------------------------- augmentation
@dataclass(frozen=True)
class Augment:
    """Random geometric augmentation (degrees, fractions of the side).

    Parameters
    ----------
    rotation : float, default=30.0
        Max rotation, degrees.
    shift : float, default=0.15
        Max width/height shift, fraction of the side.
    zoom : float, default=0.15
        Zoom range: scale in ``[1 - zoom, 1 + zoom]``.
    flip : bool, default=True
        Random horizontal and vertical flips (a top view has no up).
    """

    rotation: float = 30.0  #: max rotation, degrees
    shift: float = 0.15  #: max width/height shift, fraction of the side
    zoom: float = 0.15  #: zoom range: scale in [1 - zoom, 1 + zoom]
    flip: bool = True  #: random horizontal flip (and vertical: a top view has no up)

    def __post_init__(self) -> None:
        # NaN ranges reached cv2.getRotationMatrix2D/warpAffine as NaN matrices
        for name in ("rotation", "shift", "zoom"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"Augment: {name} must be a finite number >= 0, got {value}")
        if self.zoom >= 1:
            raise ValueError(f"Augment: zoom must be below 1 (scale 1 - zoom > 0), got {self.zoom}")

    def __call__(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One augmented copy of an (H, W, 3) uint8 image (same shape)."""
        h, w = image.shape[:2]
        angle = rng.uniform(-self.rotation, self.rotation)
        scale = rng.uniform(1 - self.zoom, 1 + self.zoom)
        m = cv2.getRotationMatrix2D((w / 2, h / 2), angle, scale)
        m[:, 2] += rng.uniform(-self.shift, self.shift, 2) * (w, h)
        out = cv2.warpAffine(
            image, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101
        )
        if self.flip and rng.random() < 0.5:
            out = out[:, ::-1]
        if self.flip and rng.random() < 0.5:
            out = out[::-1]
        return np.ascontiguousarray(out)

    def batch(self, images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Augment each image of an (N, H, W, 3) uint8 array independently."""
        return np.stack([self(im, rng) for im in images]) if len(images) else images.copy()


# ----------------------------------------------------------------------------- history
@dataclass
class History:
    """Learning curves (one value per epoch) and where early stopping kept the weights.

    Parameters
    ----------
    train_loss, train_acc, val_loss, val_acc : list of float, default=[]
        One value per epoch (validation lists empty without a validation set).
    best_epoch : int, default=-1
        Epoch (0-based) whose weights were kept.
    stopped_early : bool, default=False
        Whether early stopping ended training.
    diverged_epoch : int, default=-1
        First epoch (0-based) after which the loss or the weights were not finite (NaN or
        infinite: the step size ``lr`` too large); training stopped there and kept the best
        earlier epoch.  -1: every epoch stayed finite.
    seconds : float, default=0.0
        Wall time of training, s.
    """

    train_loss: list = field(default_factory=list)
    train_acc: list = field(default_factory=list)
    val_loss: list = field(default_factory=list)
    val_acc: list = field(default_factory=list)
    best_epoch: int = -1
    stopped_early: bool = False
    diverged_epoch: int = -1
    seconds: float = 0.0

    @property
    def epochs(self) -> int:
        return len(self.train_loss)


def check_images(images, name: str = "images") -> np.ndarray:
    """Validate an (N, H, W, 3) uint8 RGB array (or list of such images) and return it.

    Parameters
    ----------
    images : numpy.ndarray or list of numpy.ndarray
        ``(N, H, W, 3)`` uint8 RGB, or a non-empty list of ``(H, W, 3)`` uint8 images.
    name : str, default="images"
        What the images are, for the error message.

    Returns
    -------
    numpy.ndarray or list of numpy.ndarray
        ``images`` itself.

    Raises
    ------
    TypeError
        Not an array, or not uint8.
    ValueError
        Empty, a single image, or a wrong shape.
    """
    if isinstance(images, list | tuple):
        if not images:
            raise ValueError(f"{name} is empty")
        for k, im in enumerate(images):
            check_color_image(im, "rgb", name=f"{name}[{k}]")
        return images
    if not isinstance(images, np.ndarray):
        raise TypeError(f"{name} must be a numpy array (N, H, W, 3), got {type(images).__name__}")
    if images.ndim == 3 and images.shape[-1] == 3:
        raise ValueError(
            f"{name} has shape {images.shape}: one image; pass images[None] for a batch"
        )
    if images.ndim != 4 or images.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (N, H, W, 3) RGB, got {images.shape}")
    if images.dtype != np.uint8:
        raise TypeError(f"{name} must be uint8 (0-255), got {images.dtype}")
    if len(images) == 0:
        raise ValueError(f"{name} is empty")
    return images


# ----------------------------------------------------------------------------- classifier
class WeedClassifier:
    """A weed classifier (``kind`` 'cnn' or 'transfer') with its class names and preprocessing.

    Parameters
    ----------
    kind : {"transfer", "cnn"}, default="transfer"
        ``"transfer"`` (frozen EfficientNet-Lite0 + new head) or ``"cnn"`` (model-1).
    class_names : sequence of str, default=("cocklebur", "pigweed", "ragweed")
        Names of the classes, index order of the labels (at least two, distinct).
    epochs : int, default=100
        Training length, epochs (>= 1).
    batch_size : int, default=32
        Mini-batch size (>= 1).
    lr : float or None, default=None
        Learning rate; None is 1e-4 for 'cnn' (RMSprop, as the thesis) and 3e-3 for the
        transfer head (Adam).
    patience : int, default=8
        Early-stopping patience in epochs without a better validation loss (>= 1).
    augment : Augment or None, default=Augment()
        The augmentation, or None for none.
    n_augment : int, default=2
        Transfer learning: augmented copies per training image whose features are cached
        (>= 0).
    fine_tune_blocks : int, default=0
        Transfer learning: how many of the last MBConv blocks train with the head (0-16).
    weight_decay : float, default=1e-4
        Adam's weight decay (transfer learning; RMSprop for 'cnn' has none).
    seed : int, default=0
        Seed of torch and of the augmentations.
    progress : bool, default=True
        Show a tqdm progress bar over epochs.

    Raises
    ------
    ValueError
        Unknown ``kind``, class names that are not at least two distinct non-empty
        strings, or a count out of range.
    """

    def __init__(
        self,
        kind: str = "transfer",
        class_names: tuple[str, ...] | list[str] = ("cocklebur", "pigweed", "ragweed"),
        *,
        epochs: int = 100,
        batch_size: int = 32,
        lr: float | None = None,
        patience: int = 8,
        augment: Augment | None = Augment(),  # noqa: B008 - frozen dataclass, immutable
        n_augment: int = 2,
        fine_tune_blocks: int = 0,
        weight_decay: float = 1e-4,
        seed: int = 0,
        progress: bool = True,
    ):
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
        check_class_names(class_names)
        # epochs=2.5 used to fail in range() after training started; seed=-1 inside torch
        validate_params("WeedClassifier", locals(), {
            "epochs": Interval(int, 1), "batch_size": Interval(int, 1),
            "patience": Interval(int, 1), "n_augment": Interval(int, 0),
            "fine_tune_blocks": Interval(int, 0, 16), "seed": Interval(int, 0)})
        if lr is not None and not (np.isfinite(lr) and lr > 0):
            raise ValueError(f"lr must be a finite learning rate > 0 (or None), got {lr}")
        if not (np.isfinite(weight_decay) and weight_decay >= 0):
            raise ValueError(f"weight_decay must be a finite number >= 0, got {weight_decay}")
        if not 0 <= fine_tune_blocks <= 16:
            raise ValueError(f"fine_tune_blocks must be in 0..16, got {fine_tune_blocks}")
        self.kind = kind
        self.class_names = tuple(class_names)
        self.epochs = epochs
        self.batch_size = batch_size
        self.lr = lr if lr is not None else (1e-4 if kind == "cnn" else 3e-3)
        self.patience = patience
        self.augment = augment
        self.n_augment = n_augment
        self.fine_tune_blocks = fine_tune_blocks
        self.weight_decay = weight_decay
        self.seed = seed
        self.progress = progress
        self.history_: History | None = None
        self.model_: nn.Module | None = None
        self._backbone: EfficientNetLite0 | None = None

    # -- preprocessing ----------------------------------------------------------------
    @property
    def preprocessing(self) -> dict:
        """How images become tensors: whole image resized to ``size``, then normalised."""
        if self.kind == "cnn":
            return {"size": EndToEndCNN.input_size, "resize": 0, "norm": "unit"}
        return {"size": EfficientNetLite0.input_size, "resize": 0, "norm": "imagenet"}

    def _tensor(self, images) -> torch.Tensor:
        p = self.preprocessing
        return torch.from_numpy(preprocess_batch(images, p["size"], p["resize"], p["norm"]))

    def _split_point(self) -> int:
        return 16 - self.fine_tune_blocks

    def _backbone_net(self) -> EfficientNetLite0:
        if self._backbone is None:
            self._backbone = efficientnet_lite0(pretrained=True)
        return self._backbone

    def _cached_inputs(self, images, batch: int = 32) -> torch.Tensor:
        """What the trainable part sees: pooled features, or the map before the last blocks."""
        net = self._backbone_net()
        out = []
        with torch.inference_mode():
            for i in range(0, len(images), batch):
                x = self._tensor(images[i : i + batch])
                if self.fine_tune_blocks == 0:
                    out.append(net.features(x))
                else:
                    out.append(net.feature_map(x, upto=self._split_point()))
        return torch.cat(out)

    def _build_trainable(self) -> nn.Module:
        n = len(self.class_names)
        if self.kind == "cnn":
            return EndToEndCNN(n)
        head = nn.Sequential(nn.Dropout(0.2), nn.Linear(EfficientNetLite0.feature_dim, n))
        if self.fine_tune_blocks == 0:
            return head
        return _Tail(copy.deepcopy(self._backbone_net()), self._split_point(), head)

    # -- training -------------------------------------------------------------------
    def fit(self, images, labels, val_images=None, val_labels=None) -> WeedClassifier:
        """Train on (N, H, W, 3) uint8 images with integer labels; validate for early stopping.

        Without a validation set, early stopping watches the training loss.  A loss or
        weights that turn NaN or infinite (a step size ``lr`` too large) end training: the
        best earlier epoch is kept with a ``RuntimeWarning`` and ``history_.diverged_epoch``
        set.

        Parameters
        ----------
        images : numpy.ndarray or list of numpy.ndarray
            ``(N, H, W, 3)`` uint8 RGB training images (:func:`check_images`).
        labels : array-like of int
            ``(N,)`` class indices into ``class_names``.
        val_images : numpy.ndarray, list of numpy.ndarray or None, default=None
            Validation images for early stopping; None watches the training loss.
        val_labels : array-like of int or None, default=None
            Their ``(M,)`` class indices.

        Returns
        -------
        WeedClassifier
            ``self``, with ``model_`` and ``history_`` (the learning curves) set.

        Raises
        ------
        TypeError, ValueError
            Bad images or labels (:func:`check_images`, the label checks).
        FloatingPointError
            Training diverged already in the first epoch: there is no epoch to keep (and
            ``model_`` and ``history_`` are None, not an earlier fit's).
        """
        import time

        images = check_images(images)
        labels = self._check_labels(labels, len(images))
        has_val = val_images is not None
        if has_val:
            val_images = check_images(val_images, "val_images")
            val_labels = self._check_labels(val_labels, len(val_images), "val_labels")
        self.model_ = self.history_ = None  # (a fit that fails leaves no earlier fit behind)
        start = time.perf_counter()
        torch.manual_seed(self.seed)
        rng = np.random.default_rng(self.seed)
        history = History()
        if self.kind == "transfer":
            copies = [images] + [
                self.augment.batch(images, rng)
                for _ in range(self.n_augment if self.augment else 0)
            ]
            x_train = self._cached_inputs(np.concatenate(copies))
            y_train = torch.from_numpy(np.tile(labels, len(copies)))
            x_val = self._cached_inputs(val_images) if has_val else None
        else:
            x_train = None  # fresh augmentations every epoch
            y_train = torch.from_numpy(labels)
            x_val = self._tensor(val_images) if has_val else None
        y_val = torch.from_numpy(val_labels) if has_val else None

        model = self._build_trainable()
        params = [p for p in model.parameters() if p.requires_grad]
        if self.kind == "cnn":
            opt = torch.optim.RMSprop(params, lr=self.lr)
        else:
            opt = torch.optim.Adam(params, lr=self.lr, weight_decay=self.weight_decay)
        loss_fn = nn.CrossEntropyLoss()
        bar = tqdm(range(self.epochs), desc=f"{self.kind}", disable=not self.progress, leave=False)
        # a linear head on cached features is many tiny ops: one thread avoids the
        # synchronisation overhead that dominates them on a busy 2-core machine
        threads = torch.get_num_threads()
        if self.kind == "transfer" and self.fine_tune_blocks == 0:
            torch.set_num_threads(1)
        try:
            self._loop(
                bar, model, opt, loss_fn, x_train, y_train, x_val, y_val, rng, images, history
            )
        finally:
            torch.set_num_threads(threads)
            bar.close()
        model.eval()
        self.model_ = model
        history.seconds = time.perf_counter() - start
        self.history_ = history
        return self

    def _loop(self, bar, model, opt, loss_fn, x_train, y_train, x_val, y_val, rng, images, history):
        has_val = x_val is not None
        best, best_state, waited = np.inf, None, 0
        for epoch in bar:
            if x_train is None or self.kind == "cnn":
                batch_images = self.augment.batch(images, rng) if self.augment else images
                x_train = self._tensor(batch_images)
            model.train()
            order = torch.from_numpy(rng.permutation(len(y_train)))
            total, correct, seen = 0.0, 0, 0
            for i in range(0, len(order), self.batch_size):
                idx = order[i : i + self.batch_size]
                xb, yb = x_train[idx], y_train[idx]
                opt.zero_grad()
                logits = model(xb)
                loss = loss_fn(logits, yb)
                loss.backward()
                opt.step()
                total += float(loss.detach()) * len(idx)
                correct += int((logits.argmax(1) == yb).sum())
                seen += len(idx)
            history.train_loss.append(total / seen)
            history.train_acc.append(correct / seen)
            model.eval()
            if has_val:
                with torch.inference_mode():
                    logits = _batched(model, x_val, 64)
                    history.val_loss.append(float(loss_fn(logits, y_val)))
                    history.val_acc.append(float((logits.argmax(1) == y_val).float().mean()))
            monitor = history.val_loss[-1] if has_val else history.train_loss[-1]
            bar.set_postfix(loss=f"{history.train_loss[-1]:.3f}", val=f"{monitor:.3f}")
            # (weights and buffers, e.g. BatchNorm's running statistics)
            finite = np.isfinite(history.train_loss[-1]) and np.isfinite(monitor) and all(
                bool(torch.isfinite(t).all()) for t in model.state_dict().values()
                if t.is_floating_point())
            if not finite:  # NaN weights stay NaN: no later epoch can recover
                history.diverged_epoch = epoch
                losses = f"loss {history.train_loss[-1]:.3g}" + (
                    f", validation loss {monitor:.3g}" if has_val else "")
                what = (f"training diverged in epoch {epoch}: its loss or weights are not "
                        f"finite ({losses}, lr={self.lr:g})")
                if best_state is None:
                    raise FloatingPointError(
                        f"WeedClassifier: {what}, and no earlier epoch to keep; use a smaller lr")
                warnings.warn(f"WeedClassifier: {what}; stopped and kept epoch "
                              f"{history.best_epoch}", RuntimeWarning, stacklevel=3)
                break
            if monitor < best - 1e-4:
                best, waited, history.best_epoch = monitor, 0, epoch
                best_state = copy.deepcopy(model.state_dict())
            else:
                waited += 1
                if waited >= self.patience:
                    history.stopped_early = True
                    break
        model.load_state_dict(best_state)

    def _check_labels(self, labels, n: int, name: str = "labels") -> np.ndarray:
        labels = np.asarray(labels)
        if labels.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {labels.shape}")
        if not np.issubdtype(labels.dtype, np.integer):
            raise TypeError(f"{name} must be integer class indices, got {labels.dtype}")
        if labels.min() < 0 or labels.max() >= len(self.class_names):
            raise ValueError(
                f"{name} must be in 0..{len(self.class_names) - 1}, "
                f"got {labels.min()}..{labels.max()}"
            )
        return labels.astype(np.int64)

    # -- inference ------------------------------------------------------------------
    def _require_fitted(self) -> nn.Module:
        if self.model_ is None:
            raise RuntimeError("this WeedClassifier is not trained yet: call fit() or load()")
        return self.model_

    def logits(self, images, batch: int = 32) -> torch.Tensor:
        """Raw class scores (N, n_classes) for (N, H, W, 3) uint8 RGB images."""
        model = self._require_fitted()
        images = check_images(images)
        out = []
        with torch.inference_mode():
            for i in range(0, len(images), batch):
                if self.kind == "cnn":
                    out.append(model(self._tensor(images[i : i + batch])))
                else:
                    out.append(model(self._cached_inputs(images[i : i + batch])))
        return torch.cat(out)

    def predict_proba(self, images, batch: int = 32) -> np.ndarray:
        """Softmax class probabilities, (N, n_classes) float64, rows sum to 1."""
        return torch.softmax(self.logits(images, batch).double(), 1).numpy()

    def predict(self, images, batch: int = 32) -> np.ndarray:
        """Predicted class indices (N,)."""
        return self.predict_proba(images, batch).argmax(1)

    def score(self, images, labels) -> float:
        """Accuracy on labelled images (eq. 4.1)."""
        labels = self._check_labels(labels, len(check_images(images)))
        return float((self.predict(images) == labels).mean())

    # -- persistence ----------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Save the trained weights with class names and preprocessing (a small .pt file).

        For transfer learning only the trained part is stored (the head, plus fine-tuned
        blocks); the frozen ImageNet backbone comes from the weights package at load time.
        """
        model = self._require_fitted()
        state = model.state_dict()
        if isinstance(model, _Tail):
            state = {k: v for k, v in state.items() if not k.startswith("net.")} | {
                f"net.{k}": v
                for k, v in model.net.state_dict().items()
                if any(k.startswith(f"_blocks.{i}.") for i in range(self._split_point(), 16))
                or k.startswith(("_conv_head", "_bn1"))
            }
        payload = {
            "format_version": FORMAT_VERSION,
            "kind": self.kind,
            "class_names": list(self.class_names),
            "preprocessing": self.preprocessing,
            "fine_tune_blocks": self.fine_tune_blocks,
            "state_dict": state,
        }
        return write_model_file(payload, path)

    @classmethod
    def load(
        cls, path: str | Path, class_names: tuple[str, ...] | list[str] | None = None
    ) -> WeedClassifier:
        """Load a classifier saved by :meth:`save` (safe loading, ``weights_only=True``).

        ``class_names``, when given, must equal the saved ones (same names, same order),
        otherwise a ``ValueError`` says how they differ.
        """
        path = Path(path)
        payload = _read_payload(path)
        saved = tuple(payload["class_names"])
        if class_names is not None and tuple(class_names) != saved:
            raise ValueError(
                f"class names do not match the saved model {path.name}: saved {list(saved)}, "
                f"asked for {list(class_names)}"
            )
        try:
            clf = cls(payload["kind"], saved, fine_tune_blocks=payload["fine_tune_blocks"],
                      progress=False)
        except (TypeError, ValueError) as error:
            raise ValueError(f"model file {path}: {error}") from None
        model = clf._build_trainable()
        _check_weights(path, payload["state_dict"], model.state_dict(), len(saved))
        missing, unexpected = model.load_state_dict(payload["state_dict"], strict=False)
        if unexpected or (missing and not all(k.startswith("net.") for k in missing)):
            raise ValueError(
                f"{path}: weights do not fit: missing {missing}, unexpected {unexpected}"
            )
        clf.model_ = model.eval()
        return clf


def write_model_file(payload: dict, path: str | Path) -> Path:
    """``torch.save`` ``payload`` to ``path``, creating its folder; a clear error otherwise.

    Shared by :meth:`WeedClassifier.save` and
    :meth:`agbot_lite.weeds.plants.PlantClassifier.save`: torch's own errors for a folder
    ("[enforce fail at inline_container.cc:747] ... Is a directory") or a missing parent
    ("Parent directory ... does not exist") named no argument.

    Parameters
    ----------
    payload : dict
        What to save.
    path : str or Path
        The model file (its missing parent folders are created).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    IsADirectoryError
        ``path`` is a folder.
    NotADirectoryError
        A parent of ``path`` is a file.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"cannot save the model to {path}: it is a folder; give a "
                                "file name")
    for parent in reversed(path.parents):
        if parent.exists() and not parent.is_dir():
            raise NotADirectoryError(f"cannot save the model to {path}: {parent} is a file, "
                                     "not a folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(payload, path)
    return path


#: What a file written by :meth:`WeedClassifier.save` holds, and the type of each entry.
_PAYLOAD_KEYS = {"format_version": int, "kind": str, "class_names": list,
                 "preprocessing": (str, dict, type(None)), "fine_tune_blocks": int,
                 "state_dict": dict}


def _read_payload(path: Path) -> dict:
    """The dict saved by :meth:`WeedClassifier.save`; ``ValueError`` naming the file and
    what is wrong (empty, truncated or not a torch file, wrong format, missing entries)."""
    if not path.is_file():
        raise FileNotFoundError(f"no saved model at {path}")
    if path.stat().st_size == 0:
        raise ValueError(f"model file {path} is empty")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # noqa: BLE001 - torch raises several types for a bad file
        first = " ".join(str(error).split())[:160]
        raise ValueError(f"model file {path} cannot be read (truncated or not a file saved by "
                         f"WeedClassifier.save?): {type(error).__name__}: {first}") from None
    if not isinstance(payload, dict) or payload.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path} is not a WeedClassifier file (format {FORMAT_VERSION})")
    for key, kind in _PAYLOAD_KEYS.items():
        if key not in payload:
            raise ValueError(f"model file {path} has no {key!r} entry")
        if not isinstance(payload[key], kind):
            raise ValueError(f"model file {path}: {key!r} has the wrong type "
                             f"({type(payload[key]).__name__})")
    names = payload["class_names"]
    if not all(isinstance(n, str) for n in names):
        raise ValueError(f"model file {path}: class_names must be strings, got {names}")
    return payload


def _check_weights(path: Path, saved: dict, expected: dict, n_classes: int) -> None:
    """Every saved tensor has the model's shape and only finite values."""
    for key, tensor in saved.items():
        if not isinstance(tensor, torch.Tensor):
            raise ValueError(f"model file {path}: weight {key!r} is not a tensor")
        if key in expected and tensor.shape != expected[key].shape:
            wrong_count = (tuple(expected[key].shape[:1]) == (n_classes,)
                           and tuple(tensor.shape[:1]) != (n_classes,))
            hint = (f" (the file lists {n_classes} class names but these weights have "
                    f"{tensor.shape[0]} outputs)") if wrong_count else ""
            raise ValueError(f"model file {path}: weight {key!r} has shape "
                             f"{tuple(tensor.shape)}, the model needs "
                             f"{tuple(expected[key].shape)}{hint}")
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            raise ValueError(f"model file {path}: weight {key!r} holds NaN or infinite values")


def _batched(model: nn.Module, x: torch.Tensor, batch: int) -> torch.Tensor:
    return torch.cat([model(x[i : i + batch]) for i in range(0, len(x), batch)])


class _Tail(nn.Module):
    """The last EfficientNet blocks + head conv + pooling + new head, on cached maps."""

    def __init__(self, net: EfficientNetLite0, start: int, head: nn.Module):
        super().__init__()
        self.net, self.start, self.head = net, start, head
        for p in net.parameters():
            p.requires_grad_(False)
        for b in net._blocks[start:]:
            for p in b.parameters():
                p.requires_grad_(True)
        for m in (net._conv_head, net._bn1):
            for p in m.parameters():
                p.requires_grad_(True)

    def train(self, mode: bool = True):
        super().train(mode)
        self.net.eval()
        return self

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        import torch.nn.functional as F

        for b in self.net._blocks[self.start :]:
            x = b(x)
        x = F.relu6(self.net._bn1(self.net._conv_head(x)))
        return self.head(x.mean(dim=(2, 3)))
