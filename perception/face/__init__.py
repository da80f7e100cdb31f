"""Face emotion CNN of thesis Table 3-11 (:class:`FaceCNN`): training, checkpoints, evaluation, inference.

Four checkpoints ship (:data:`CHECKPOINTS`): ``"fer2013"`` (:data:`DEFAULT_CHECKPOINT`), the double-conv
variant trained on real FER2013 faces for real cameras (two learning-rate cycles; ``"fer2013_stage1"`` is it
after the first); ``"fer2013_thesis"``, the thesis' network trained the same way; and ``"synthetic"``,
trained on the simulated person's cartoon faces, which the simulated person and the guessing game load by
name. Network, preprocessing, training recipes, checkpoint format and measured accuracies:
``perception/README.md`` ("Face CNN").

Modules: ``network`` (the CNN), ``checkpoints`` (the shipped checkpoints, the file format), ``augment`` and
``training``, ``inference`` (:class:`FaceClassifier`), ``evaluation`` (accuracy reports, confusion plots).
"""

from perception.face.checkpoints import (
    CHECKPOINT_FORMAT,
    CHECKPOINTS,
    DEFAULT_CHECKPOINT,
    FER2013_CHECKPOINT,
    FER2013_STAGE1_CHECKPOINT,
    FER2013_THESIS_CHECKPOINT,
    SYNTHETIC_CHECKPOINT,
    WEIGHTS_DIR,
    load_checkpoint,
    save_checkpoint,
    set_checkpoint_meta,
)
from perception.face.evaluation import evaluate, plot_confusion, save_report
from perception.face.inference import FaceClassifier
from perception.face.network import FaceCNN
from perception.face.training import TrainConfig, TrainResult, train_face_cnn
from perception.streams.fer2013 import (
    FER_USAGES,
    LabeledFaces,
    load_fer2013,
    load_fer2013_folder,
    read_fer2013,
    write_fer2013,
)

__all__ = [
    "CHECKPOINTS",
    "CHECKPOINT_FORMAT",
    "DEFAULT_CHECKPOINT",
    "FER2013_CHECKPOINT",
    "FER2013_STAGE1_CHECKPOINT",
    "FER2013_THESIS_CHECKPOINT",
    "SYNTHETIC_CHECKPOINT",
    "FER_USAGES",
    "WEIGHTS_DIR",
    "FaceCNN",
    "FaceClassifier",
    "LabeledFaces",
    "TrainConfig",
    "TrainResult",
    "evaluate",
    "load_checkpoint",
    "load_fer2013",
    "load_fer2013_folder",
    "read_fer2013",
    "plot_confusion",
    "save_checkpoint",
    "save_report",
    "set_checkpoint_meta",
    "train_face_cnn",
    "write_fer2013",
]
