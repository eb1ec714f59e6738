//! A fully connected layer (y = x·Wᵀ + b, optionally followed by tanh, ReLU or ELU) as one candle
//! op with a hand-written backward pass, both on the `gemm` kernels candle itself uses.
//!
//! Composed from candle's ops a layer is a transpose, a matmul, a broadcast add (whose backward
//! is a strided reduction) and a tanh: four graph nodes forward and more backward, each with
//! ~2 µs of overhead, which dominated PPO's updates on 64-unit layers. Tests compare values and
//! gradients with the composed version.
use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};
use gemm::{gemm, Parallelism};

/// An activation fused into the layer. Each one's derivative is a function of its output y,
/// which is all the backward pass keeps: tanh 1 − y², ReLU [y > 0], ELU (α = 1) 1 if y > 0 else
/// y + 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fused {
    /// None (a plain affine layer).
    Identity,
    /// tanh (the fast rational approximation of `fast_tanh`).
    Tanh,
    /// max(0, x).
    Relu,
    /// x if x > 0 else eˣ − 1.
    Elu,
}

/// The layer op with its fused activation.
pub struct LinearOp {
    /// The activation applied to the output.
    pub act: Fused,
}

fn contiguous<'a>(s: &'a CpuStorage, l: &Layout) -> candle_core::Result<&'a [f32]> {
    let CpuStorage::F32(d) = s else {
        candle_core::bail!("linear op supports f32 only")
    };
    let Some((a, b)) = l.contiguous_offsets() else {
        candle_core::bail!("linear op needs contiguous inputs")
    };
    Ok(&d[a..b])
}

/// A new m×n row-major `lhs[m×k] · rhs[k×n]`, the operands row-major with the given (row,
/// column) strides, stored by the kernel straight into fresh memory (no zero fill first, and
/// no read of it: accumulating into a bias-filled output instead made the representation bench
/// 15 % slower, the kernel then taking a slower path).
fn product(
    (m, n, k): (usize, usize, usize),
    lhs: &[f32],
    (lhs_rs, lhs_cs): (usize, usize),
    rhs: &[f32],
    (rhs_rs, rhs_cs): (usize, usize),
) -> Vec<f32> {
    if m * n * k == 0 {
        return vec![0.0; m * n];
    }
    assert!((m - 1) * lhs_rs + (k - 1) * lhs_cs < lhs.len());
    assert!((k - 1) * rhs_rs + (n - 1) * rhs_cs < rhs.len());
    let mut dst = Vec::with_capacity(m * n);
    // SAFETY: dst has room for m·n elements, all of which the kernel stores (read_dst false)
    // before the length is set; lhs and rhs hold every element the strides reach (asserted).
    unsafe {
        gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            false,
            lhs.as_ptr(),
            lhs_cs as isize,
            lhs_rs as isize,
            rhs.as_ptr(),
            rhs_cs as isize,
            rhs_rs as isize,
            0.0,
            1.0,
            false,
            false,
            false,
            Parallelism::None,
        );
        dst.set_len(m * n);
    }
    dst
}

impl CustomOp3 for LinearOp {
    fn name(&self) -> &'static str {
        "linear"
    }

    fn cpu_fwd(
        &self,
        sx: &CpuStorage,
        lx: &Layout,
        sw: &CpuStorage,
        lw: &Layout,
        sb: &CpuStorage,
        lb: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (x, w, b) = (
            contiguous(sx, lx)?,
            contiguous(sw, lw)?,
            contiguous(sb, lb)?,
        );
        let (&[batch, inp], &[out, inp_w]) = (lx.dims(), lw.dims()) else {
            candle_core::bail!(
                "linear op: x must be [B, I] and W [O, I], got {:?} and {:?}",
                lx.dims(),
                lw.dims()
            )
        };
        if inp != inp_w || b.len() != out {
            candle_core::bail!(
                "linear op: x {:?}, W {:?}, b {:?} do not fit",
                lx.dims(),
                lw.dims(),
                lb.dims()
            );
        }
        let y = forward(x, w, b, (batch, inp, out), self.act);
        Ok((CpuStorage::F32(y), Shape::from((batch, out))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _b: &Tensor,
        res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (batch, inp) = x.dims2()?;
        let out = w.dims2()?.0;
        let dz = grad.flatten_all()?.to_vec1::<f32>()?;
        let dev = x.device();
        // dx only where x depends on something being trained (not for data inputs).
        let (dx, params) = with_slice(x, |xv| {
            with_slice(w, |wv| {
                with_slice(res, |y| {
                    let dims = (batch, inp, out);
                    backward(xv, wv, y, dz, dims, self.act, x.track_op(), true)
                })
            })
        })???;
        let (dw, db) = params.expect("parameter gradients were asked for");
        Ok((
            dx.map(|dx| Tensor::from_vec(dx, (batch, inp), dev))
                .transpose()?,
            Some(Tensor::from_vec(dw, (out, inp), dev)?),
            Some(Tensor::from_vec(db, out, dev)?),
        ))
    }
}

/// `act(x·Wᵀ + b)` on row-major slices: x `[batch, inp]`, W `[out, inp]`, b `[out]`.
pub(crate) fn forward(
    x: &[f32],
    w: &[f32],
    b: &[f32],
    (batch, inp, out): (usize, usize, usize),
    act: Fused,
) -> Vec<f32> {
    // y = x · Wᵀ: element (k = i, n = o) of Wᵀ is W[o, i].
    let mut y = product((batch, out, inp), x, (inp, 1), w, (1, inp));
    add_bias_act(&mut y, b, act == Fused::Relu);
    match act {
        Fused::Tanh => {
            let pre = y.clone();
            crate::fast_tanh::tanh_slice(&pre, &mut y);
        }
        Fused::Elu => crate::fast_exp::elu_in_place(&mut y),
        Fused::Identity | Fused::Relu => {}
    }
    y
}

/// Gradients of a layer [`forward`] given its input x, weights W, output y and the gradient dy
/// with respect to y: (dx if `want_dx`, (dW, db) if `want_params`).
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub(crate) fn backward(
    x: &[f32],
    w: &[f32],
    y: &[f32],
    mut dz: Vec<f32>,
    (batch, inp, out): (usize, usize, usize),
    act: Fused,
    want_dx: bool,
    want_params: bool,
) -> (Option<Vec<f32>>, Option<(Vec<f32>, Vec<f32>)>) {
    act_grad(&mut dz, y, act);
    // dx = dz · W.
    let dx = want_dx.then(|| product((batch, inp, out), &dz, (out, 1), w, (inp, 1)));
    let params = want_params.then(|| {
        // dW = dzᵀ · x: element (m = o, k = b) of dzᵀ is dz[b, o].
        let dw = product((out, inp, batch), &dz, (1, out), x, (inp, 1));
        let mut db = vec![0.0f32; out];
        column_sums(&dz, &mut db);
        (dw, db)
    });
    (dx, params)
}

crate::simd::wide_fn!(
    /// y[r] += b for every row r, then ReLU if `relu` (NaN stays NaN), in one pass.
    fn add_bias_act(y: &mut [f32], b: &[f32], relu: bool) => add_bias_act_portable
);

#[inline(always)]
fn add_bias_act_portable(y: &mut [f32], b: &[f32], relu: bool) {
    for row in y.chunks_mut(b.len()) {
        if relu {
            // Not `max(0.0)`, which turns NaN into 0: a NaN must reach the loss, where it stops
            // training (a NaN weight otherwise hides as a dead unit).
            row.iter_mut().zip(b).for_each(|(v, bias)| {
                let t = *v + bias;
                *v = if t < 0.0 { 0.0 } else { t };
            });
        } else {
            row.iter_mut().zip(b).for_each(|(v, bias)| *v += bias);
        }
    }
}

crate::simd::wide_fn!(
    /// dz ⊙= act'(y), each derivative written through the output y: tanh 1 − y², ReLU
    /// [y > 0], ELU 1 if y > 0 else y + 1.
    fn act_grad(dz: &mut [f32], y: &[f32], act: Fused) => act_grad_portable
);

#[inline(always)]
fn act_grad_portable(dz: &mut [f32], y: &[f32], act: Fused) {
    let pairs = dz.iter_mut().zip(y);
    match act {
        Fused::Identity => {}
        Fused::Tanh => pairs.for_each(|(g, &y)| *g *= 1.0 - y * y),
        Fused::Relu => pairs.for_each(|(g, &y)| *g *= f32::from(y > 0.0)),
        Fused::Elu => pairs.for_each(|(g, &y)| *g *= if y > 0.0 { 1.0 } else { y + 1.0 }),
    }
}

crate::simd::wide_fn!(
    /// sums[j] += Σ_r m[r, j], rows taken in order.
    fn column_sums(m: &[f32], sums: &mut [f32]) => column_sums_portable
);

#[inline(always)]
fn column_sums_portable(m: &[f32], sums: &mut [f32]) {
    for row in m.chunks(sums.len()) {
        sums.iter_mut().zip(row).for_each(|(d, g)| *d += g);
    }
}

/// Calls `f` on a CPU f32 tensor's elements in row-major order, in place when contiguous.
pub(crate) fn with_slice<R>(t: &Tensor, f: impl FnOnce(&[f32]) -> R) -> candle_core::Result<R> {
    {
        let (storage, layout) = t.storage_and_layout();
        if let candle_core::Storage::Cpu(s) = &*storage {
            if let Ok(v) = contiguous(s, layout) {
                return Ok(f(v));
            }
        }
    }
    Ok(f(&t.flatten_all()?.to_vec1::<f32>()?))
}

/// y = x·Wᵀ + b (then tanh if `tanh`) for `x [B, I]`, `w [O, I]`, `b [O]`.
pub fn linear(x: &Tensor, w: &Tensor, b: &Tensor, tanh: bool) -> candle_core::Result<Tensor> {
    linear_act(x, w, b, if tanh { Fused::Tanh } else { Fused::Identity })
}

/// y = act(x·Wᵀ + b): the fused op on CPU f32, candle's composed ops elsewhere.
pub fn linear_act(x: &Tensor, w: &Tensor, b: &Tensor, act: Fused) -> candle_core::Result<Tensor> {
    if x.device().is_cpu() && x.dtype() == candle_core::DType::F32 {
        x.contiguous()?
            .apply_op3(&w.contiguous()?, &b.contiguous()?, LinearOp { act })
    } else {
        let y = x.matmul(&w.t()?)?.broadcast_add(b)?;
        match act {
            Fused::Identity => Ok(y),
            Fused::Tanh => y.tanh(),
            Fused::Relu => y.relu(),
            Fused::Elu => y.elu(1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};
    use rand::{Rng, SeedableRng};

    /// The dispatched elementwise loops (AVX-512F or AVX2 here) give the portable loops' bits.
    #[test]
    fn the_wide_loops_give_the_portable_bits() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(8);
        let (rows, cols) = (37, 19);
        let mut r =
            |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-2.0f32..2.0)).collect() };
        let (m, b, y) = (r(rows * cols), r(cols), r(rows * cols));
        let same = |p: &[f32], q: &[f32]| p.iter().zip(q).all(|(a, b)| a.to_bits() == b.to_bits());
        for relu in [false, true] {
            let (mut p, mut q) = (m.clone(), m.clone());
            add_bias_act(&mut p, &b, relu);
            add_bias_act_portable(&mut q, &b, relu);
            assert!(same(&p, &q), "bias, relu {relu}");
        }
        for act in [Fused::Identity, Fused::Tanh, Fused::Relu, Fused::Elu] {
            let (mut p, mut q) = (m.clone(), m.clone());
            act_grad(&mut p, &y, act);
            act_grad_portable(&mut q, &y, act);
            assert!(same(&p, &q), "{act:?}");
        }
        let (mut p, mut q) = (b.clone(), b.clone());
        column_sums(&m, &mut p);
        column_sums_portable(&m, &mut q);
        assert!(same(&p, &q), "column sums");
    }

    /// A NaN input comes out NaN through every activation (so that it reaches the loss).
    #[test]
    fn nan_passes_through_every_activation() {
        let (x, w, b) = ([f32::NAN, 1.0], [1.0f32, 1.0], [0.0f32]);
        for act in [Fused::Identity, Fused::Tanh, Fused::Relu, Fused::Elu] {
            let y = forward(&x, &w, &b, (1, 2, 1), act);
            assert!(y[0].is_nan(), "{act:?}: {}", y[0]);
        }
    }

    /// A data input (tracking nothing) gets no dx, and W's and b's gradients are unchanged.
    #[test]
    fn a_data_input_gets_no_gradient_and_the_weights_theirs() {
        let dev = Device::Cpu;
        let x = Tensor::from_vec(vec![0.5f32, -1.0, 2.0, 0.25, 1.5, -0.5], (2, 3), &dev).unwrap();
        let w = Var::from_tensor(&Tensor::from_vec(vec![0.1f32, -0.2, 0.3], (1, 3), &dev).unwrap())
            .unwrap();
        let b = Var::from_tensor(&Tensor::from_vec(vec![0.05f32], 1, &dev).unwrap()).unwrap();
        let g = linear_act(&x, w.as_tensor(), b.as_tensor(), Fused::Identity)
            .unwrap()
            .sum_all()
            .unwrap()
            .backward()
            .unwrap();
        assert!(g.get(&x).is_none());
        // d(Σ y)/dW = Σ_rows x = (0.5 + 0.25, −1 + 1.5, 2 − 0.5); d/db = 2 rows.
        let dw = g
            .get(w.as_tensor())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        assert_eq!(dw, vec![0.75, 0.5, 1.5]);
        let db = g.get(b.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
        assert_eq!(db, vec![2.0]);
    }

    #[test]
    fn values_and_gradients_equal_the_composed_layer() {
        let dev = Device::Cpu;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let mut r = |n: usize| {
            (0..n)
                .map(|_| rng.random_range(-1.0f32..1.0))
                .collect::<Vec<_>>()
        };
        let (bsz, i, o) = (7, 5, 3);
        for act in [Fused::Identity, Fused::Tanh, Fused::Relu, Fused::Elu] {
            let (xv, wv, bv, up) = (r(bsz * i), r(o * i), r(o), r(bsz * o));
            let mk = |v: &Vec<f32>, s: &[usize]| {
                Var::from_tensor(&Tensor::from_vec(v.clone(), s, &dev).unwrap()).unwrap()
            };
            let (x1, w1, b1) = (mk(&xv, &[bsz, i]), mk(&wv, &[o, i]), mk(&bv, &[o]));
            let (x2, w2, b2) = (mk(&xv, &[bsz, i]), mk(&wv, &[o, i]), mk(&bv, &[o]));
            let upstream = Tensor::from_vec(up, (bsz, o), &dev).unwrap();
            let fused = linear_act(x1.as_tensor(), w1.as_tensor(), b1.as_tensor(), act).unwrap();
            let mut composed = x2
                .as_tensor()
                .matmul(&w2.as_tensor().t().unwrap())
                .unwrap()
                .broadcast_add(b2.as_tensor())
                .unwrap();
            composed = match act {
                Fused::Identity => composed,
                Fused::Tanh => composed.tanh().unwrap(),
                Fused::Relu => composed.relu().unwrap(),
                Fused::Elu => composed.elu(1.0).unwrap(),
            };
            let g1 = fused
                .mul(&upstream)
                .unwrap()
                .sum_all()
                .unwrap()
                .backward()
                .unwrap();
            let g2 = composed
                .mul(&upstream)
                .unwrap()
                .sum_all()
                .unwrap()
                .backward()
                .unwrap();
            let close = |a: &Tensor, b: &Tensor| {
                let (a, b) = (
                    a.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
                    b.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
                );
                a.len() == b.len() && a.iter().zip(&b).all(|(p, q)| (p - q).abs() < 1e-5)
            };
            assert!(close(&fused, &composed), "values, {act:?}");
            for ((v1, v2), name) in [(&x1, &x2), (&w1, &w2), (&b1, &b2)]
                .into_iter()
                .zip(["dx", "dW", "db"])
            {
                assert!(
                    close(
                        g1.get(v1.as_tensor()).unwrap(),
                        g2.get(v2.as_tensor()).unwrap()
                    ),
                    "{name}, {act:?}"
                );
            }
        }
    }
}
