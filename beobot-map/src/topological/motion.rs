//! Motion along the map: the intersection rule of 5.2.1 in time independent of the distance.

use rand::{Rng, RngExt};

use super::{Location, MAX_BRANCH_CHOICES, TopologicalMap, TopologicalMapError};

impl TopologicalMap {
    /// Moves `loc` by `distance_m` meters along its segment (positive towards fraction 1),
    /// following the intersection rule of 5.2.1: past the segment end, the excess continues
    /// on a segment starting at the end node (past the start when moving backwards, on a
    /// segment ending at the start node, entered at fraction 1); with several candidates
    /// `choose(candidates)` returns the index of the one to take; with none the location
    /// stops at the end. A location with one candidate does not call `choose`.
    ///
    /// Any finite distance is accepted and the time does not grow with it: loops without
    /// choices are skipped arithmetically ([`walk`](Self::walk)), and at most
    /// [`MAX_BRANCH_CHOICES`] choices are made.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`], [`TopologicalMapError::NonFiniteDistance`],
    /// [`TopologicalMapError::BadChoice`] when `choose` returns an out-of-range index,
    /// [`TopologicalMapError::TooManyBranches`] when the move needs more choices.
    ///
    /// ```
    /// use beobot_map::topological::{Location, TopologicalMap};
    /// use nalgebra::Point2;
    /// // A T: segment 0 runs west→center; segments 1 (north) and 2 (south) leave it.
    /// let nodes = vec![
    ///     Point2::new(-10.0, 0.0), Point2::new(0.0, 0.0),
    ///     Point2::new(0.0, 5.0), Point2::new(0.0, -5.0),
    /// ];
    /// let map = TopologicalMap::new(nodes, vec![[0, 1], [1, 2], [1, 3]],
    ///     vec![vec![0], vec![1], vec![2]]).unwrap();
    /// let moved = map.advance_with(Location::new(0, 0.5), 6.0, |c| c.len() - 1).unwrap();
    /// assert_eq!(moved, Location::new(2, 0.2)); // 1 m onto the south branch
    /// ```
    pub fn advance_with<C>(
        &self,
        loc: Location,
        distance_m: f64,
        choose: C,
    ) -> Result<Location, TopologicalMapError>
    where
        C: FnMut(&[usize]) -> usize,
    {
        self.advance_blocked_with(loc, distance_m, choose)
            .map(|a| a.location)
    }

    /// [`advance_with`](Self::advance_with), also reporting how many meters of the move a
    /// dead end stopped ([`Advance::blocked_m`]; 0 when the move was made in full). A
    /// localizer uses it to tell a hypothesis that waits at a dead end while the robot
    /// drives on.
    ///
    /// # Errors
    /// As [`advance_with`](Self::advance_with).
    ///
    /// ```
    /// use beobot_map::topological::{Location, TopologicalMap};
    /// use nalgebra::Point2;
    /// let map = TopologicalMap::new(
    ///     vec![Point2::new(0.0, 0.0), Point2::new(10.0, 0.0)], vec![[0, 1]], vec![vec![0]],
    /// ).unwrap();
    /// let a = map.advance_blocked_with(Location::new(0, 0.8), 3.0, |_| 0).unwrap();
    /// assert_eq!(a.location, Location::new(0, 1.0));
    /// assert!((a.blocked_m - 1.0).abs() < 1e-9); // 2 m to the end, 1 m stopped there
    /// ```
    pub fn advance_blocked_with<C>(
        &self,
        loc: Location,
        distance_m: f64,
        mut choose: C,
    ) -> Result<Advance, TopologicalMapError>
    where
        C: FnMut(&[usize]) -> usize,
    {
        let (mut seg, forward, mut remaining) = self.start_move(loc, distance_m)?;
        for _ in 0..=MAX_BRANCH_CHOICES {
            match self.walk(seg, forward, remaining)? {
                Walk::Arrived(location) => {
                    return Ok(Advance {
                        location,
                        blocked_m: 0.0,
                    });
                }
                Walk::DeadEnd {
                    location,
                    blocked_m,
                } => {
                    return Ok(Advance {
                        location,
                        blocked_m,
                    });
                }
                Walk::Branch {
                    candidates,
                    remaining_m,
                } => {
                    seg = pick(candidates, &mut choose)?.unwrap_or(seg);
                    remaining = remaining_m;
                }
            }
        }
        Err(TopologicalMapError::TooManyBranches {
            limit: MAX_BRANCH_CHOICES,
        })
    }

    /// Validates a move and returns where it starts: the segment, the direction
    /// (`true` = towards fraction 1) and the meters to go measured from the segment's
    /// entry end (its start when moving forward, its end when moving backward).
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`], [`TopologicalMapError::NonFiniteDistance`].
    pub fn start_move(
        &self,
        loc: Location,
        distance_m: f64,
    ) -> Result<(usize, bool, f64), TopologicalMapError> {
        self.validate(loc)?;
        if !distance_m.is_finite() {
            return Err(TopologicalMapError::NonFiniteDistance { distance_m });
        }
        let len = self.seg_len(loc.segment);
        Ok(if distance_m >= 0.0 {
            (loc.segment, true, loc.fraction * len + distance_m)
        } else {
            (loc.segment, false, (1.0 - loc.fraction) * len - distance_m)
        })
    }

    /// Follows a move from the entry end of `segment` (see [`start_move`](Self::start_move))
    /// through every intersection with a single continuation, until it arrives inside a
    /// segment ([`Walk::Arrived`]), runs into a dead end ([`Walk::DeadEnd`]) or reaches a
    /// node with several continuing segments. Loops without choices are handled
    /// arithmetically, so the time is O(segments), whatever `remaining_m`.
    ///
    /// # Errors
    /// [`TopologicalMapError::InvalidLocation`] for an unknown segment,
    /// [`TopologicalMapError::NonFiniteDistance`] unless `remaining_m` is finite and
    /// non-negative (as [`start_move`](Self::start_move) returns it).
    pub fn walk(
        &self,
        segment: usize,
        forward: bool,
        remaining_m: f64,
    ) -> Result<Walk<'_>, TopologicalMapError> {
        if segment >= self.segments.len() {
            return Err(TopologicalMapError::InvalidLocation {
                segment,
                fraction: if forward { 0.0 } else { 1.0 },
                segments: self.segments.len(),
            });
        }
        if !(remaining_m.is_finite() && remaining_m >= 0.0) {
            return Err(TopologicalMapError::NonFiniteDistance {
                distance_m: remaining_m,
            });
        }
        let (mut seg, mut r) = (segment, remaining_m);
        // Brent's cycle detection on the forced walk: a checkpoint segment, moved to the
        // current one after 1, 2, 4, ... hops; meters driven since it was set.
        let (mut mark, mut since_mark, mut hops, mut next_mark) = (seg, 0.0, 0usize, 1usize);
        loop {
            let len = self.seg_len(seg);
            if r <= len {
                let along = if forward { r } else { len - r };
                return Ok(Walk::Arrived(Location::new(
                    seg,
                    (along / len).clamp(0.0, 1.0),
                )));
            }
            r -= len;
            let nodes = &self.seg_nodes[seg];
            let next = if forward {
                &self.starts_at[nodes[nodes.len() - 1]]
            } else {
                &self.ends_at[nodes[0]]
            };
            match next.len() {
                0 => {
                    let end = if forward { 1.0 } else { 0.0 };
                    return Ok(Walk::DeadEnd {
                        location: Location::new(seg, end),
                        blocked_m: r,
                    });
                }
                1 => {}
                _ => {
                    return Ok(Walk::Branch {
                        candidates: next,
                        remaining_m: r,
                    });
                }
            }
            since_mark += len;
            seg = next[0];
            hops += 1;
            if seg == mark {
                // Back where the checkpoint was, with no choice on the way: the walk repeats
                // every `since_mark` meters. Skip the whole laps, keeping the last one (a
                // remainder of 0 ends at the far end of the lap, as the walk would).
                if r > since_mark {
                    let rest = r % since_mark;
                    r = if rest > 0.0 { rest } else { since_mark };
                }
                since_mark = 0.0;
            }
            if hops == next_mark {
                mark = seg;
                since_mark = 0.0;
                next_mark = next_mark.saturating_mul(2);
            }
        }
    }

    /// [`advance_with`](Self::advance_with) choosing uniformly among continuing segments
    /// with the caller's RNG (5.2.1: "we randomly select one").
    ///
    /// # Errors
    /// As [`advance_with`](Self::advance_with), except `BadChoice`.
    pub fn advance<R: Rng + ?Sized>(
        &self,
        loc: Location,
        distance_m: f64,
        rng: &mut R,
    ) -> Result<Location, TopologicalMapError> {
        self.advance_with(loc, distance_m, |c| rng.random_range(0..c.len()))
    }

    /// [`advance_blocked_with`](Self::advance_blocked_with) choosing uniformly among
    /// continuing segments with the caller's RNG, as [`advance`](Self::advance) does (the
    /// same draws, so both give the same location).
    ///
    /// # Errors
    /// As [`advance`](Self::advance).
    pub fn advance_blocked<R: Rng + ?Sized>(
        &self,
        loc: Location,
        distance_m: f64,
        rng: &mut R,
    ) -> Result<Advance, TopologicalMapError> {
        self.advance_blocked_with(loc, distance_m, |c| rng.random_range(0..c.len()))
    }
}

/// Where a move along the map ended ([`TopologicalMap::advance_blocked_with`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Advance {
    /// The location reached.
    pub location: Location,
    /// Meters of the move not made because it ran into a dead end (the location is then
    /// that end); 0 otherwise. Never negative.
    pub blocked_m: f64,
}

/// Where [`TopologicalMap::walk`] stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Walk<'a> {
    /// The move ends here.
    Arrived(Location),
    /// The move ran into a dead end (a node no segment continues from) and stops there.
    DeadEnd {
        /// The dead end: fraction 1 moving forward, 0 moving backward.
        location: Location,
        /// Meters of the move left when it reached the dead end (0 or more).
        blocked_m: f64,
    },
    /// The move reached a node with several continuing segments (entered at the same end
    /// as the one it left by: their start when moving forward, their end when backward).
    Branch {
        /// The continuing segments.
        candidates: &'a [usize],
        /// Meters still to go from the node.
        remaining_m: f64,
    },
}

/// Picks one candidate: none → `None`, one → it, several → the chooser's pick.
fn pick<C: FnMut(&[usize]) -> usize>(
    candidates: &[usize],
    choose: &mut C,
) -> Result<Option<usize>, TopologicalMapError> {
    match candidates.len() {
        0 => Ok(None),
        1 => Ok(Some(candidates[0])),
        n => {
            let choice = choose(candidates);
            candidates
                .get(choice)
                .copied()
                .map(Some)
                .ok_or(TopologicalMapError::BadChoice {
                    choice,
                    candidates: n,
                })
        }
    }
}
