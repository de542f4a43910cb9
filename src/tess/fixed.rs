//! The 16.16 fixed-point arithmetic of the D3D11 reference tessellator.
//!
//! Every domain coordinate the reference produces is a multiple of 1/65536: tess factors
//! are converted to 16.16 fixed point once, and from there all point placement is integer
//! arithmetic (multiplication by a table of rounded reciprocals, then a rounding shift).
//! This is why llvmpipe reports 1/3 as 21845/65536 = 0.33332825 rather than the nearest
//! f32 to 1/3. Reproducing the integer steps exactly is what makes the oracle bit-exact.

/// A 16.16 fixed-point number (the reference's `FXP`).
pub type Fxp = i32;

/// Bits after the binary point.
pub const FRACTION_BITS: u32 = 16;
/// The fraction's bits.
pub const FRACTION_MASK: Fxp = 0x0000_ffff;
/// The integer part's bits (the sign bit excluded: factors are never negative).
pub const INTEGER_MASK: Fxp = 0x7fff_0000;
/// 1.0.
pub const ONE: Fxp = 1 << FRACTION_BITS;
/// 0.5.
pub const ONE_HALF: Fxp = 0x0000_8000;
/// 1/3 truncated, as the reference's `FXP_ONE_THIRD`.
pub const ONE_THIRD: Fxp = 0x0000_5555;
/// 2/3 truncated, as the reference's `FXP_TWO_THIRDS`.
pub const TWO_THIRDS: Fxp = 0x0000_aaaa;

/// Largest tess factor the hardware honours (D3D11 and `GL_MAX_TESS_GEN_LEVEL` = 64).
pub const MAX_FACTOR: usize = 64;

/// `1/n` in 16.16, rounded to nearest, for n = 0..=64; entry 0 is unused.
/// Rounding to nearest rather than truncating matters: 1/6 is 0x2aab, not 0x2aaa.
pub const RECIPROCAL: [Fxp; MAX_FACTOR + 1] = {
    let mut table = [0; MAX_FACTOR + 1];
    table[0] = -1;
    let mut n = 1;
    while n <= MAX_FACTOR {
        // round(65536 / n), ties up (65536/n is never exactly k + 1/2 for n <= 64 but 1).
        table[n] = ((2 * 65536 + n as i64) / (2 * n as i64)) as Fxp;
        n += 1;
    }
    table
};

/// Converts an f32 to unsigned 15.16 fixed point with round-to-nearest-even, as the
/// reference's `floatToIDotF<15, 16, false>`: NaN and negative values become 0, values
/// below 2^-17 become 0, values of 2^15 and above saturate.
pub fn float_to_fixed(input: f32) -> Fxp {
    const MANTISSA_BITS: i32 = 23;
    const EXPONENT_BIAS: i32 = 127;
    const HIDDEN_BIT: i32 = 1 << MANTISSA_BITS;
    const MANTISSA_MASK: i32 = HIDDEN_BIT - 1;
    const INT_BITS: i32 = 15;
    const FRAC_BITS: i32 = FRACTION_BITS as i32;
    // The float whose bit pattern is 2^15: the first value that no longer fits.
    const MAX_POS_FLOAT_BITS: i32 = (EXPONENT_BIAS + INT_BITS) << MANTISSA_BITS;

    let bits = input.to_bits() as i32;
    let unbiased_exponent = ((bits & 0x7f80_0000) >> MANTISSA_BITS) - EXPONENT_BIAS;
    let negative = bits < 0;

    let nan = unbiased_exponent == EXPONENT_BIAS + 1 && (bits & MANTISSA_MASK) != 0;
    // NaN converts to 0, and so does every negative value (the format is unsigned).
    if nan || negative {
        0
    } else if bits >= MAX_POS_FLOAT_BITS {
        // The reference returns ~0 here (all ones); callers never get this far because
        // factors are clamped to 64 first.
        !0
    } else if unbiased_exponent < -FRAC_BITS - 1 {
        0
    } else {
        let mut out = (bits & MANTISSA_MASK) | HIDDEN_BIT;
        let extra_bits = MANTISSA_BITS - FRAC_BITS - unbiased_exponent;
        if extra_bits >= 0 {
            let lsb = 1 << extra_bits;
            let extra_mask = lsb - 1;
            let half = lsb >> 1;
            // Round to nearest, ties to even at the last kept bit.
            if (out & lsb) != 0 || (out & extra_mask) > half {
                out += half;
            }
            out >> extra_bits
        } else {
            out << -extra_bits
        }
    }
}

/// The exact f32 value of a 16.16 number (every such value in range is representable).
pub fn fixed_to_float(input: Fxp) -> f32 {
    (input >> FRACTION_BITS) as f32 + (input & FRACTION_MASK) as f32 / (1 << FRACTION_BITS) as f32
}

/// The smallest whole number at or above `input` (the reference's `fxpCeil`).
pub fn ceil(input: Fxp) -> Fxp {
    if input & FRACTION_MASK != 0 {
        (input & INTEGER_MASK) + ONE
    } else {
        input
    }
}

/// The whole part of a non-negative `input` (the reference's `fxpFloor`).
pub fn floor(input: Fxp) -> Fxp {
    input & INTEGER_MASK
}

/// Flushes denormals to zero, keeping the sign (D3D float rules).
fn flush_denorm(a: f32) -> f32 {
    if a.to_bits() & 0x7fff_ffff < 0x0080_0000 {
        f32::from_bits(a.to_bits() & 0x8000_0000)
    } else {
        a
    }
}

/// IEEE 754R minimum with the reference's NaN rule: a NaN second operand yields the first.
pub fn d3d_min(a: f32, b: f32) -> f32 {
    let (fa, fb) = (flush_denorm(a), flush_denorm(b));
    if fb.is_nan() {
        a
    } else if fa == 0.0 && fb == 0.0 {
        if fa.is_sign_negative() { a } else { b }
    } else if fa < fb {
        a
    } else {
        b
    }
}

/// IEEE 754R maximum with the reference's NaN rule: a NaN second operand yields the first.
pub fn d3d_max(a: f32, b: f32) -> f32 {
    let (fa, fb) = (flush_denorm(a), flush_denorm(b));
    if fb.is_nan() {
        a
    } else if fa == 0.0 && fb == 0.0 {
        if fb.is_sign_negative() { a } else { b }
    } else if fa >= fb {
        a
    } else {
        b
    }
}

/// Clears the most significant set bit (of the low 32), as the reference's `RemoveMSB`.
pub fn remove_msb(val: i32) -> i32 {
    if val <= 0 {
        return 0;
    }
    let msb = 1i32 << (31 - val.leading_zeros());
    val & !msb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reciprocal_table_matches_the_reference_entries() {
        // Spot checks against the published table, including its rounded-up entries.
        assert_eq!(RECIPROCAL[1], 0x10000);
        assert_eq!(RECIPROCAL[3], 0x5555);
        assert_eq!(RECIPROCAL[6], 0x2aab);
        assert_eq!(RECIPROCAL[7], 0x2492);
        assert_eq!(RECIPROCAL[10], 0x199a);
        assert_eq!(RECIPROCAL[17], 0xf0f);
        assert_eq!(RECIPROCAL[20], 0xccd);
        assert_eq!(RECIPROCAL[47], 0x572);
        assert_eq!(RECIPROCAL[63], 0x410);
        assert_eq!(RECIPROCAL[64], 0x400);
    }

    #[test]
    fn float_to_fixed_rounds_to_nearest_even() {
        assert_eq!(float_to_fixed(1.0), ONE);
        assert_eq!(float_to_fixed(2.5), 0x28000);
        assert_eq!(float_to_fixed(64.0), 64 << 16);
        assert_eq!(float_to_fixed(f32::NAN), 0);
        assert_eq!(float_to_fixed(-3.0), 0);
        assert_eq!(float_to_fixed(1e-7), 0);
        // 1/3 in f32 is 0x3eaaaaab; in 16.16 it is 0x5555 after rounding 0x5555.58.
        assert_eq!(float_to_fixed(1.0 / 3.0), 0x5555);
        // An exact tie at bit 16 (2^-17) rounds to even, i.e. down to 0.
        assert_eq!(float_to_fixed(1.0 / 131072.0), 0);
        assert_eq!(float_to_fixed(3.0 / 131072.0), 2);
    }

    #[test]
    fn fixed_to_float_is_exact() {
        assert_eq!(fixed_to_float(21845).to_bits(), 0x3eaa_aa00);
        assert_eq!(fixed_to_float(13107).to_bits(), 0x3e4c_cc00);
        assert_eq!(fixed_to_float(ONE), 1.0);
    }

    #[test]
    fn d3d_min_max_map_nan_to_the_bound() {
        assert_eq!(d3d_max(1.0, f32::NAN), 1.0);
        assert_eq!(d3d_min(64.0, f32::INFINITY), 64.0);
        assert_eq!(d3d_min(64.0, d3d_max(2.0, 1e30)), 64.0);
        assert_eq!(d3d_max(2.0, 1e-40), 2.0);
    }

    #[test]
    fn remove_msb_clears_the_top_bit() {
        assert_eq!(remove_msb(1), 0);
        assert_eq!(remove_msb(6), 2);
        assert_eq!(remove_msb(31), 15);
        assert_eq!(remove_msb(0), 0);
    }
}
