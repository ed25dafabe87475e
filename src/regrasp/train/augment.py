"""Training-time augmentation of the front camera's colours.

The objects' colours are drawn independently of every physical property (docs/objects.md),
so an object's hue says which object it is and nothing about whether a grasp on it holds. A
model trained on a few dozen objects can still learn the hue as a name for each object and
carry that object's outcomes to a new object of similar colour. ``rotate_hue`` turns each
training example's front image about the grey axis of RGB by its own random angle: edges,
shading, highlights and grey (the gripper) stay as they are; every hue turns, the table's
brown checker with the object's. The GelSight images are left alone (their colours are the
sensor's lights, which encode the surface normals).
"""

from __future__ import annotations

import math

import torch

# The hue turns' generator is seeded as the crops' is, plus this, so turning the hues leaves
# the crops (and the rest of a run's random draws) as they were.
HUE_SEED_OFFSET = 500_009


def hue_rotation_matrices(angles_rad: torch.Tensor) -> torch.Tensor:
    """(B,) angles -> (B, 3, 3) rotations of RGB about the grey axis (1, 1, 1) / sqrt(3):
    grey stays grey, 2 pi / 3 moves red to green, green to blue and blue to red."""
    cos, sin = torch.cos(angles_rad), torch.sin(angles_rad)
    eye = torch.eye(3, dtype=angles_rad.dtype)
    ones = torch.ones(3, 3, dtype=angles_rad.dtype)
    # The cross-product matrix of the unit grey axis: cross = [[0, -1, 1], [1, 0, -1], [-1, 1, 0]].
    cross = torch.tensor([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]], dtype=eye.dtype)
    return (
        cos[:, None, None] * eye
        + ((1.0 - cos) / 3.0)[:, None, None] * ones
        + (sin / math.sqrt(3.0))[:, None, None] * cross
    )


def rotate_hue(images: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """(B, H, W, 3) uint8 images, each turned about the grey axis by an angle drawn
    uniformly in [0, 2 pi) from ``generator``; values cut to 0-255 and rounded."""
    if images.dtype != torch.uint8 or images.ndim != 4 or images.shape[-1] != 3:
        raise ValueError(f"rotate_hue: expected (B, H, W, 3) uint8, got {tuple(images.shape)}")
    angles = torch.rand(images.shape[0], generator=generator, dtype=torch.float64) * 2 * math.pi
    return turn_hue(images, hue_rotation_matrices(angles))


def turn_hue(images: torch.Tensor, matrices: torch.Tensor) -> torch.Tensor:
    """(B, H, W, 3) uint8 images, image i turned by ``matrices[i]`` (B, 3, 3; from
    ``hue_rotation_matrices``), computed in float32, rounded and cut to 0-255."""
    m = matrices.to(torch.float32).to(images.device)
    turned = torch.einsum("bij,bhwj->bhwi", m, images.float())
    return turned.round_().clamp_(0, 255).to(torch.uint8)
