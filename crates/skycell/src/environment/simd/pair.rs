//! The two-ABS pair search's loop, written once for every register width:
//! both ABSs' best-user searches over their users in one loop (two
//! independent searches the CPU overlaps), each user's three gain rows
//! read where they lie. What a search does with a user (the quotient, its
//! estimate and certificate, what it keeps) is its register width's
//! ([`Visit`]: `kernel8`'s `Search` on 512-bit registers, `kernel8_avx2`'s
//! `Half` on 256-bit ones, a row of 8 in two halves).

/// A register of f64 lanes.
pub(super) trait Lanes: Copy {
    /// The lanes from `p` on (unaligned).
    ///
    /// # Safety
    /// The CPU has the register's instruction set; `p` points at as many
    /// f64 as the register has lanes.
    unsafe fn load(p: *const f64) -> Self;
}

/// One ABS's best-user search over its users, one user at a time.
pub(super) trait Visit {
    /// Its register.
    type R: Lanes;

    /// User `u` (its index in the ABS's users) with its rows: its gains
    /// from its own ABS, from the other ABS and from the GBS (read when
    /// `GBS`), the noise, the other ABS's powers and the GBS's power.
    ///
    /// # Safety
    /// The CPU has the register's instruction set.
    #[allow(clippy::too_many_arguments)]
    unsafe fn visit<const GBS: bool>(
        &mut self,
        u: usize,
        own: Self::R,
        other: Self::R,
        gbs: Self::R,
        noise: Self::R,
        p_other: Self::R,
        p_gbs: Self::R,
    );
}

/// What both searches read besides their state: the gain blocks of ABS 0,
/// ABS 1 and the GBS (each row u at `u * 8`, offset to the lanes searched),
/// the users of each ABS, the noise, each ABS's powers, the GBS's power,
/// and zeros for a missing GBS.
pub(super) struct Rows<'a, R> {
    pub(super) blocks: [*const f64; 3],
    pub(super) mine: [&'a [usize]; 2],
    pub(super) noise: R,
    pub(super) power: [R; 2],
    pub(super) p_gbs: R,
    pub(super) zero: R,
}

/// Runs the searches `s[0]` (ABS 0 against ABS 1's powers) and `s[1]` (ABS 1
/// against ABS 0's) over their users: together while both have users, then
/// the longer one's rest.
///
/// # Safety
/// The CPU has the register's instruction set; every user in `rows.mine`
/// indexes a row inside each block.
#[inline(always)]
pub(super) unsafe fn search_both<V: Visit, const GBS: bool>(rows: &Rows<'_, V::R>, s: &mut [V; 2]) {
    let Rows { blocks: [g0, g1, g2], mine, noise, power: [p0, p1], p_gbs, zero } = *rows;
    // SAFETY: the caller's features and rows.
    unsafe {
        let row = |base: *const f64, u: usize| V::R::load(base.add(u * 8));
        let gbs_row = |u: usize| if GBS { row(g2, u) } else { zero };
        let [s0, s1] = s;
        let both = mine[0].len().min(mine[1].len());
        for u in 0..both {
            let (a, b) = (mine[0][u], mine[1][u]);
            s0.visit::<GBS>(u, row(g0, a), row(g1, a), gbs_row(a), noise, p1, p_gbs);
            s1.visit::<GBS>(u, row(g1, b), row(g0, b), gbs_row(b), noise, p0, p_gbs);
        }
        for (u, &a) in mine[0].iter().enumerate().skip(both) {
            s0.visit::<GBS>(u, row(g0, a), row(g1, a), gbs_row(a), noise, p1, p_gbs);
        }
        for (u, &b) in mine[1].iter().enumerate().skip(both) {
            s1.visit::<GBS>(u, row(g1, b), row(g0, b), gbs_row(b), noise, p0, p_gbs);
        }
    }
}
