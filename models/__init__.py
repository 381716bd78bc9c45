"""The plant's MJCF sources, installed as the package ``cooparm_mj.models`` (``pyproject.toml``
maps this folder there) so that a wheel carries them; ``cooparm_mj.plant.builder`` reads them with
``importlib.resources``. This file holds no code."""
