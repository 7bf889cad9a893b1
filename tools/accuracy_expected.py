#!/usr/bin/env python3
"""Independent SSIM/PSNR values for tests/accuracy/MetricsTest.cpp (scikit-image, Debian
python3-skimage 0.19). The image pairs are closed-form so C++ and Python build the same pixels;
values are rounded to float32 first, as the C++ images hold floats.

usage: /usr/bin/python3 tools/accuracy_expected.py
"""
import numpy as np
from skimage.metrics import peak_signal_noise_ratio, structural_similarity


def pair_gray():
    y, x = np.mgrid[0:24, 0:32].astype(np.float64)
    a = 0.5 + 0.4 * np.sin(0.3 * x) * np.cos(0.2 * y)
    b = np.clip(a + 0.1 * np.sin(1.7 * x + 0.9 * y), 0.0, 1.0)
    return a.astype(np.float32).astype(np.float64), b.astype(np.float32).astype(np.float64)


def pair_rgb():
    y, x = np.mgrid[0:20, 0:28].astype(np.float64)
    a = np.stack([x / 27.0, y / 19.0, 0.5 + 0.5 * np.sin(0.5 * x + 0.3 * y)], axis=-1)
    b = np.stack([np.round(a[..., 0] * 8) / 8, 1.0 - a[..., 1] * 0.9,
                  a[..., 2] * 0.7 + 0.15], axis=-1)
    return a.astype(np.float32).astype(np.float64), b.astype(np.float32).astype(np.float64)


def main():
    kw = dict(data_range=1.0, gaussian_weights=True, sigma=1.5, use_sample_covariance=False)
    a, b = pair_gray()
    print("gray ssim %.10f psnr %.10f" % (structural_similarity(a, b, **kw),
                                           peak_signal_noise_ratio(a, b, data_range=1.0)))
    a, b = pair_rgb()
    print("rgb  ssim %.10f psnr %.10f" % (structural_similarity(a, b, channel_axis=-1, **kw),
                                           peak_signal_noise_ratio(a, b, data_range=1.0)))


if __name__ == "__main__":
    main()
