"""The NAO V6 MuJoCo model: parameters (nao_v6_params.yaml), builder (build_model.py), MJCF (nao_v6.xml)."""
from pathlib import Path

MODEL_DIR = Path(__file__).resolve().parent
MODEL_XML = MODEL_DIR / "nao_v6.xml"
MODEL_URDF = MODEL_DIR / "nao_v6.urdf"     # same tree, NAO URDF frame names (build_urdf.py)
PARAMS_YAML = MODEL_DIR / "nao_v6_params.yaml"
