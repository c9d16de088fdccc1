#!/usr/bin/env python3
"""The PyTorch peers of `text2scene bench` on the same CPU, same shapes, random weights.

  clip: the CLIP ViT-B/32 image tower (224², patch 32, width 768, 12 layers, 12 heads, MLP 3072,
        QuickGELU, projection 512), forward + cosine loss against a fixed text embedding +
        backward to the pixels only (weights frozen), as the tool's detail/parts steps need.
  lnsf: the local neural style field MLP: N points x --inputs (384 as in the tool: 256 Fourier
        features + 128 eigenfunctions; the part enters through its base colour), five 256-wide
        ReLU layers, 3 outputs with tanh; forward + backward including the weight gradients (a
        training step without the optimiser update).

Prints one JSON object: {"model", "batch" or "points", "threads", "ms" (per image for clip, per
step for lnsf), "reps", "torch"}. Best of --reps timed runs after one warm-up.
Usage: torch_baseline.py clip --batch 8 --threads 1 [--reps 3]
       torch_baseline.py lnsf --points 60000 --threads 2 [--reps 3]
"""
import argparse
import json
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class QuickGELU(nn.Module):
    def forward(self, x):
        return x * torch.sigmoid(1.702 * x)


class Block(nn.Module):
    def __init__(self, width, heads, mlp):
        super().__init__()
        self.ln_1 = nn.LayerNorm(width)
        self.attn = nn.MultiheadAttention(width, heads, batch_first=True)
        self.ln_2 = nn.LayerNorm(width)
        self.mlp = nn.Sequential(nn.Linear(width, mlp), QuickGELU(), nn.Linear(mlp, width))

    def forward(self, x):
        h = self.ln_1(x)
        x = x + self.attn(h, h, h, need_weights=False)[0]
        return x + self.mlp(self.ln_2(x))


class VisionTower(nn.Module):
    def __init__(self, size=224, patch=32, width=768, layers=12, heads=12, mlp=3072, proj=512):
        super().__init__()
        self.conv1 = nn.Conv2d(3, width, patch, stride=patch, bias=False)
        n = (size // patch) ** 2
        self.cls = nn.Parameter(torch.randn(width) * width ** -0.5)
        self.pos = nn.Parameter(torch.randn(n + 1, width) * 0.01)
        self.ln_pre = nn.LayerNorm(width)
        self.blocks = nn.Sequential(*[Block(width, heads, mlp) for _ in range(layers)])
        self.ln_post = nn.LayerNorm(width)
        self.proj = nn.Parameter(torch.randn(width, proj) * width ** -0.5)

    def forward(self, px):
        x = self.conv1(px).flatten(2).transpose(1, 2)
        x = torch.cat([self.cls.expand(x.shape[0], 1, -1), x], dim=1) + self.pos
        x = self.blocks(self.ln_pre(x))
        return self.ln_post(x[:, 0]) @ self.proj


def best_ms(step, reps):
    step()  # warm-up
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        step()
        best = min(best, (time.perf_counter() - t0) * 1e3)
    return best


def run_clip(batch, reps):
    torch.manual_seed(0)
    model = VisionTower().eval()
    for p in model.parameters():
        p.requires_grad_(False)
    text = F.normalize(torch.randn(512), dim=0)
    px = torch.rand(batch, 3, 224, 224)

    def step():
        x = px.clone().requires_grad_(True)
        emb = F.normalize(model(x), dim=-1)
        loss = (1 - emb @ text).mean()
        loss.backward()
        return x.grad

    return best_ms(step, reps) / batch


def run_lnsf(points, inputs, reps):
    torch.manual_seed(0)
    layers = [nn.Linear(inputs, 256), nn.ReLU()]
    for _ in range(4):
        layers += [nn.Linear(256, 256), nn.ReLU()]
    layers += [nn.Linear(256, 3), nn.Tanh()]
    mlp = nn.Sequential(*layers)
    x = torch.randn(points, inputs)
    g = torch.randn(points, 3)

    def step():
        mlp.zero_grad(set_to_none=True)
        out = mlp(x)
        out.backward(g)

    return best_ms(step, reps)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model", choices=["clip", "lnsf"])
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--points", type=int, default=60000)
    ap.add_argument("--inputs", type=int, default=384)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reps", type=int, default=3)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    res = {"model": a.model, "threads": a.threads, "reps": a.reps, "torch": torch.__version__}
    if a.model == "clip":
        res["batch"] = a.batch
        res["ms"] = run_clip(a.batch, a.reps)
    else:
        res["points"] = a.points
        res["inputs"] = a.inputs
        res["ms"] = run_lnsf(a.points, a.inputs, a.reps)
    json.dump(res, sys.stdout)
    print()


if __name__ == "__main__":
    main()
