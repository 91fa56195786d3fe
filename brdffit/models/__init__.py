"""BRDF models: pure lobe functions and the registry that names them."""

from .beckmann import (
    beckmann_aniso_lambda,
    beckmann_aniso_ndf,
    beckmann_g1,
    beckmann_lambda,
    beckmann_lobe,
    beckmann_ndf,
    smith_g2,
)
from .cook_torrance import cook_torrance_lobe, schlick_fresnel, vcavity_g
from .gaussian import gaussian_lobe, gaussian_ndf, gaussian_normalisation
from .ggx import ggx_aniso_lambda, ggx_aniso_lobe, ggx_aniso_ndf, ggx_g1, ggx_lambda, ggx_lobe, ggx_ndf
from .heidrich_seidel import heidrich_seidel_lobe
from .phong import blinn_phong_lobe, blinn_phong_ndf, phong_lobe
from .registry import LOBES, LobeSpec, Model, get, names
from .ward import ward_lobe

__all__ = [
    "LOBES",
    "LobeSpec",
    "Model",
    "get",
    "names",
    "beckmann_aniso_lambda",
    "beckmann_aniso_ndf",
    "beckmann_g1",
    "beckmann_lambda",
    "beckmann_lobe",
    "beckmann_ndf",
    "smith_g2",
    "cook_torrance_lobe",
    "schlick_fresnel",
    "vcavity_g",
    "gaussian_lobe",
    "gaussian_ndf",
    "gaussian_normalisation",
    "ggx_aniso_lambda",
    "ggx_aniso_lobe",
    "ggx_aniso_ndf",
    "ggx_g1",
    "ggx_lambda",
    "ggx_lobe",
    "ggx_ndf",
    "heidrich_seidel_lobe",
    "blinn_phong_lobe",
    "blinn_phong_ndf",
    "phong_lobe",
    "ward_lobe",
]
