"""Validation on real data.

For each real dataset (the shipped ones, listed in ``experiments/data/datasets.toml``, or any a
lab brings with a scene whose ``[specimen]`` table describes the sample) and each reading of the
rest curvature (``model.bending_frame`` normal / material) the muscle is fitted with three
mechanisms:

``microstructure``
    case B (two phases, Lambda = 0.3): the amorphous phase and the bending rigidity soften with
    temperature, the stored twist is released (the paper's mechanism); no thermal untwist.
``untwist``
    case A (one phase; C_tot and B soften): the stress-free twist shifts by ``u (T - T_ref)``
    (thermal untwist, Haines et al. 2014); no two-phase balance.
``both``
    case B with thermal untwist.

=====================  ===========================================================================
module                 what it holds
=====================  ===========================================================================
:mod:`.datasets`       the shipped datasets and their specimens
:mod:`.bounds`         the parameters each mechanism frees, within physical bounds
:mod:`.scoring`        a fit and its scores (:class:`~.scoring.ValidationFit`), verdicts by AIC
:mod:`.ply`            a ply as its fibres; the fibre carried between specimens and diameters
:mod:`.transfer`       a specimen predicted from another's fibre, and the ladder
=====================  ===========================================================================
"""

from tcpa.validation.bounds import MECHANISMS, READINGS
from tcpa.validation.datasets import RealDataset, shipped_datasets
from tcpa.validation.scoring import ValidationFit, fit_one, table, verdict

__all__ = ["MECHANISMS", "READINGS", "RealDataset", "ValidationFit", "fit_one", "shipped_datasets", "table", "verdict"]
