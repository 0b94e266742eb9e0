"""The joint controllers: one module per controller declaring it and its law (`pid`, `fic`, `observer_pd`,
`model_based`, `computed_torque`), the contract they follow (`base`), their list (`registry`), and what
runs them: `batch` (the laws on a population's (N, 6) arrays, for the numpy engine), `tracks` (the
per-sample inputs a scenario computes for them: the feedforward, the computed-torque terms) and
`linear` (each law's discrete linear state-space form). The compiled kernel's code for each
controller is written from the same laws (`sim.engines.compiled.templates.control`).

The declarations are pure Python and `sim.names` reads them; the numpy parts load on first use of
their names below, so `import sim.names` loads no numpy.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "base": ["Controller", "Sample", "Track"],
        "registry": ["REGISTRY", "controller"],
        "batch": ["BatchController", "make_controller", "PID", "FIC", "ObserverPD", "ModelBased", "ComputedTorque"],
        "tracks": ["feedforward_torque", "controller_tracks", "joint_accelerations"],
        "linear": ["LinearForm", "linear_form"],
    },
)
