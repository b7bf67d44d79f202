//! The rendered person: an articulated body of capsules and ellipsoids driven by a skeleton and
//! sized by it, and each person's appearance (skin from the skin table's skin rows, clothes,
//! sleeves, hair).
//!
//! Shapes, from the skeleton's joints (world mm): the head an ellipsoid around the head joint
//! (0.62 × 0.78 × 1 of its height, which is 0.13 of the head's height above the floor), hair on
//! its top and back; the neck, the torso (three capsules: a central one from the hip centre to
//! the shoulder centre and one down each side), upper arms, forearms, hands (a capsule from the
//! wrist through the hand joint), thighs, shanks and feet. Limb radii are fixed fractions of the
//! person's height; their lengths are the skeleton's own.

use super::motion::Skeleton;
use super::placement::Placement;
use super::settings::Sleeves;
use crate::recognition::msrc12::joint;
use gesticam_core::math::Vec3;
use rand_core::Rng;
use rand_pcg::Pcg32;

/// What a surface is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Material {
    /// Skin (face, neck, hands, bare arms).
    Skin,
    /// The head: skin in front, hair on the top and back.
    Head,
    /// The shirt.
    Shirt,
    /// The trousers.
    Trousers,
    /// The shoes.
    Shoes,
}

/// A shape in world coordinates (mm).
#[derive(Clone, Copy, Debug)]
pub enum Shape {
    /// The points within `radius` of the segment `a`–`b`.
    Capsule {
        /// One end.
        a: Vec3,
        /// The other end.
        b: Vec3,
        /// Radius.
        radius: f32,
    },
    /// An ellipsoid with centre `c`, unit axes `axes` (rows) and semi-axes `radii`.
    Ellipsoid {
        /// Centre.
        c: Vec3,
        /// Its three unit axes.
        axes: [Vec3; 3],
        /// Semi-axes along them.
        radii: [f32; 3],
    },
}

impl Shape {
    /// A sphere that holds the shape: centre and radius.
    pub fn bounds(&self) -> (Vec3, f32) {
        match *self {
            Shape::Capsule { a, b, radius } => {
                let c = a.add(b).scale(0.5);
                (c, a.sub(b).norm() * 0.5 + radius)
            }
            Shape::Ellipsoid { c, radii, .. } => (c, radii[0].max(radii[1]).max(radii[2])),
        }
    }
}

/// Which hand a part is (the truth's visibility and the tests look at where hands render).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hand {
    /// Not a hand.
    No,
    /// The left hand.
    Left,
    /// The right hand.
    Right,
}

/// One part of the body.
#[derive(Clone, Copy, Debug)]
pub struct Part {
    /// Its shape.
    pub shape: Shape,
    /// Its material.
    pub material: Material,
    /// Which hand it is.
    pub hand: Hand,
}

/// How one person looks, RGB in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Appearance {
    /// Skin colour (a skin row of the table).
    pub skin: [f32; 3],
    /// Shirt colour.
    pub shirt: [f32; 3],
    /// Trousers colour.
    pub trousers: [f32; 3],
    /// Hair colour.
    pub hair: [f32; 3],
    /// Shoes colour.
    pub shoes: [f32; 3],
    /// Long sleeves (else short).
    pub long_sleeves: bool,
}

/// Draws a person's appearance: skin from `skin_rows` (RGB), clothes at random but never
/// colours `is_skin` calls skin (a skin-coloured shirt is another test), hair from a few
/// natural colours.
pub fn draw_appearance(
    rng: &mut Pcg32,
    skin_rows: &[[u8; 3]],
    sleeves: Sleeves,
    is_skin: impl Fn([f32; 3]) -> bool,
) -> Appearance {
    let unit = |rng: &mut Pcg32| (rng.next_u32() >> 8) as f32 / 16_777_216.0;
    let pick = skin_rows[(rng.next_u64() % skin_rows.len() as u64) as usize];
    let skin = pick.map(|c| f32::from(c) / 255.0);
    let cloth = |rng: &mut Pcg32| loop {
        // hue, saturation and value of everyday clothes
        let (h, s, v) = (unit(rng), 0.15 + 0.7 * unit(rng), 0.15 + 0.7 * unit(rng));
        let c = hsv(h, s, v);
        if !is_skin(c) {
            return c;
        }
    };
    let shirt = cloth(rng);
    let trousers = cloth(rng);
    const HAIR: [[f32; 3]; 5] = [
        [0.08, 0.06, 0.05],
        [0.25, 0.16, 0.09],
        [0.45, 0.32, 0.18],
        [0.62, 0.52, 0.35],
        [0.35, 0.35, 0.35],
    ];
    let hair = HAIR[(rng.next_u32() % 5) as usize];
    let shoes = [0.1, 0.09, 0.08];
    let long_sleeves = match sleeves {
        Sleeves::Long => true,
        Sleeves::Short => false,
        Sleeves::Mixed => rng.next_u32() & 1 == 0,
    };
    Appearance {
        skin,
        shirt,
        trousers,
        hair,
        shoes,
        long_sleeves,
    }
}

fn hsv(h: f32, s: f32, v: f32) -> [f32; 3] {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    match i as i32 % 6 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// The body parts of a skeleton placed in the world; `height_mm` is the person's head height
/// above the floor (the limb radii scale with it).
pub fn parts(s: &Skeleton, place: &Placement, height_mm: f32, look: &Appearance) -> Vec<Part> {
    let j = |i: usize| place.to_world(s[i]);
    let k = height_mm / 1600.0;
    let mut out = Vec::with_capacity(20);
    let mut cap = |a: Vec3, b: Vec3, r: f32, m: Material, hand: Hand| {
        out.push(Part {
            shape: Shape::Capsule {
                a,
                b,
                radius: r * k,
            },
            material: m,
            hand,
        })
    };
    let (head, sc, spine, hip) = (
        j(joint::HEAD),
        j(joint::SHOULDER_CENTER),
        j(joint::SPINE),
        j(joint::HIP_CENTER),
    );
    // neck and torso
    cap(sc, head.add(sc).scale(0.5), 42.0, Material::Skin, Hand::No);
    cap(
        hip,
        sc.add(spine.sub(sc).scale(0.15)),
        115.0,
        Material::Shirt,
        Hand::No,
    );
    for (sh, hp) in [(joint::SHOULDER_L, 12), (joint::SHOULDER_R, 16)] {
        let (a, b) = (j(sh), j(hp));
        let inward = sc.sub(a).scale(0.25);
        cap(a.add(inward), b, 70.0, Material::Shirt, Hand::No);
    }
    // arms
    for (sh, el, wr, ha, which) in [
        (
            joint::SHOULDER_L,
            joint::ELBOW_L,
            joint::WRIST_L,
            joint::HAND_L,
            Hand::Left,
        ),
        (
            joint::SHOULDER_R,
            joint::ELBOW_R,
            joint::WRIST_R,
            joint::HAND_R,
            Hand::Right,
        ),
    ] {
        let (a, e, w, h) = (j(sh), j(el), j(wr), j(ha));
        if look.long_sleeves {
            cap(a, e, 46.0, Material::Shirt, Hand::No);
            cap(e, w, 38.0, Material::Shirt, Hand::No);
        } else {
            let mid = a.add(e).scale(0.5);
            cap(a, mid, 48.0, Material::Shirt, Hand::No);
            cap(mid, e, 40.0, Material::Skin, Hand::No);
            cap(e, w, 34.0, Material::Skin, Hand::No);
        }
        // the hand: from the wrist through the hand joint, as long as 0.11 of the height
        let dir = h.sub(w).normalized().unwrap_or(Vec3::new(0.0, 1.0, 0.0));
        let tip = w.add(dir.scale(110.0 * k));
        cap(w.add(dir.scale(12.0 * k)), tip, 40.0, Material::Skin, which);
    }
    // legs
    for base in [12, 16] {
        let (hp, kn, an, ft) = (j(base), j(base + 1), j(base + 2), j(base + 3));
        cap(hp, kn, 65.0, Material::Trousers, Hand::No);
        cap(kn, an, 50.0, Material::Trousers, Hand::No);
        cap(an, ft, 40.0, Material::Shoes, Hand::No);
    }
    // head: up along the neck, forward from the shoulder line
    let up = head
        .sub(sc)
        .normalized()
        .unwrap_or(Vec3::new(0.0, -1.0, 0.0));
    let lateral = j(joint::SHOULDER_L).sub(j(joint::SHOULDER_R));
    let fwd = lateral
        .cross(up)
        .normalized()
        .unwrap_or(Vec3::new(0.0, 0.0, -1.0));
    let side = up.cross(fwd);
    let hh = 0.13 * height_mm * 0.5;
    out.push(Part {
        shape: Shape::Ellipsoid {
            c: head,
            axes: [side, up, fwd],
            radii: [0.62 * hh, hh, 0.78 * hh],
        },
        material: Material::Head,
        hand: Hand::No,
    });
    out
}

/// The person's head height above the floor (`floor_y` the floor's world `y`, down positive),
/// from the head joint.
pub fn head_height(s: &Skeleton, place: &Placement, floor_y: f32) -> f32 {
    floor_y - place.to_world(s[joint::HEAD]).y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clothes_are_never_skin_coloured_and_appearance_is_seeded() {
        use rand_core::SeedableRng;
        let rows = [[200u8, 150, 120], [150, 100, 80]];
        let reddish = |c: [f32; 3]| c[0] > c[1] && c[1] > c[2];
        let mut a = Pcg32::seed_from_u64(4);
        let mut b = Pcg32::seed_from_u64(4);
        for _ in 0..50 {
            let la = draw_appearance(&mut a, &rows, Sleeves::Mixed, reddish);
            let lb = draw_appearance(&mut b, &rows, Sleeves::Mixed, reddish);
            assert_eq!(la, lb);
            assert!(!reddish(la.shirt) && !reddish(la.trousers));
            assert!(
                rows.iter()
                    .any(|r| r.map(|c| f32::from(c) / 255.0) == la.skin)
            );
        }
    }
}
