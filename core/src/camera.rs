//! Cameras and the stereo rig: pinhole intrinsics with OpenCV/Bouguet distortion, extrinsics,
//! projection of world points to pixels and back-projection of pixels to rays.
//!
//! Model (the thesis's `M_int · M_ext` followed by division by the third coordinate, plus
//! distortion, identical to OpenCV's `projectPoints` for zero skew):
//!
//! ```text
//! X_c = R · X_w + T                      (world mm → camera mm)
//! x = X_c.x / X_c.z,  y = X_c.y / X_c.z  (normalised, requires X_c.z > Z_MIN_MM)
//! r² = x² + y²,  ρ = 1 + k1 r² + k2 r⁴ + k3 r⁶
//! x_d = ρ x + 2 p1 x y + p2 (r² + 2x²)
//! y_d = ρ y + p1 (r² + 2y²) + 2 p2 x y
//! u = fx x_d + skew y_d + cx,  v = fy y_d + cy
//! ```
//!
//! Guarantees: a [`Camera`] exists only with finite parameters, positive focal lengths and a
//! proper rotation (`|RᵀR − I| ≤ 1e-4`, `det R > 0`); its projection never divides by zero (points
//! at or behind `Z_MIN_MM` are an error), and undistortion either converges to within
//! [`UNDISTORT_TOLERANCE`] or says it did not.
//!
//! The rig is what `gesticam-calib` produces and the pipeline consumes; it travels as TOML on the
//! host and as a postcard blob with a versioned header ([`StereoRig::to_postcard`]) to the board.

use crate::math::{Mat3, Vec3};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Points closer to the camera plane than this (mm, along the optical axis) are not projected.
pub const Z_MIN_MM: f32 = 1e-3;
/// Undistortion stops when the re-distorted point is within this of the target (normalised
/// image coordinates; ≈ 5·10⁻⁴ px at a 500 px focal length).
pub const UNDISTORT_TOLERANCE: f32 = 1e-6;
/// Most Newton iterations spent undistorting one point.
pub const UNDISTORT_MAX_ITERATIONS: u32 = 20;

/// What went wrong in a camera operation.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum CameraError {
    /// A parameter is NaN or infinite; names which.
    NonFinite(&'static str),
    /// A focal length is not positive; names which.
    NonPositiveFocal(&'static str),
    /// The rotation is not orthonormal with positive determinant (largest `|RᵀR − I|` entry).
    NotARotation {
        /// Largest deviation of `RᵀR` from the identity.
        orthonormality_error: f32,
        /// The determinant found.
        det: f32,
    },
    /// The point lies at or behind the camera plane (`z_mm` in camera coordinates).
    BehindCamera {
        /// Depth of the point in camera coordinates.
        z_mm: f32,
    },
    /// A pixel or point given is NaN or infinite.
    NonFiniteInput,
    /// Undistortion did not converge (the pixel lies beyond where the distortion is invertible).
    UndistortDiverged {
        /// Remaining residual in normalised coordinates.
        residual: f32,
    },
    /// The image size is zero.
    EmptyImage,
    /// The two cameras of a rig have different image sizes.
    SizeMismatch,
    /// The two cameras of a rig share one centre (no baseline to triangulate with).
    NoBaseline,
    /// Two rays are parallel: they meet nowhere.
    ParallelRays,
}

impl fmt::Display for CameraError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CameraError::NonFinite(what) => write!(f, "camera parameter {what} is not finite"),
            CameraError::NonPositiveFocal(what) => write!(f, "focal length {what} must be > 0"),
            CameraError::NotARotation {
                orthonormality_error,
                det,
            } => write!(
                f,
                "rotation is not a rotation (|RᵀR−I| = {orthonormality_error}, det = {det})"
            ),
            CameraError::BehindCamera { z_mm } => {
                write!(f, "point is behind the camera (z = {z_mm} mm)")
            }
            CameraError::NonFiniteInput => write!(f, "input coordinate is not finite"),
            CameraError::UndistortDiverged { residual } => {
                write!(f, "undistortion did not converge (residual {residual})")
            }
            CameraError::EmptyImage => write!(f, "image size is zero"),
            CameraError::SizeMismatch => write!(f, "the rig's cameras have different image sizes"),
            CameraError::NoBaseline => {
                write!(f, "the rig's cameras share one centre (no baseline)")
            }
            CameraError::ParallelRays => write!(f, "the rays are parallel"),
        }
    }
}

impl core::error::Error for CameraError {}

/// Lens distortion in OpenCV's order `(k1, k2, p1, p2, k3)`: radial `k`, tangential `p`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Distortion {
    /// Radial r² coefficient.
    pub k1: f32,
    /// Radial r⁴ coefficient.
    pub k2: f32,
    /// Tangential coefficient p1.
    pub p1: f32,
    /// Tangential coefficient p2.
    pub p2: f32,
    /// Radial r⁶ coefficient.
    pub k3: f32,
}

impl Distortion {
    /// As `[k1, k2, p1, p2, k3]`.
    pub fn to_array(self) -> [f32; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }
    /// From `[k1, k2, p1, p2, k3]`.
    pub fn from_array(a: [f32; 5]) -> Self {
        Distortion {
            k1: a[0],
            k2: a[1],
            p1: a[2],
            p2: a[3],
            k3: a[4],
        }
    }

    /// Distorts normalised coordinates `(x, y)`.
    pub fn apply(&self, x: f32, y: f32) -> (f32, f32) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xy2 = 2.0 * x * y;
        (
            x * radial + self.p1 * xy2 + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + self.p2 * xy2,
        )
    }

    /// Inverts [`Distortion::apply`] by Newton's method on the 2x2 Jacobian, starting from the
    /// distorted point. Converges to [`UNDISTORT_TOLERANCE`] or returns
    /// [`CameraError::UndistortDiverged`].
    pub fn remove(&self, xd: f32, yd: f32) -> Result<(f32, f32), CameraError> {
        if !(xd.is_finite() && yd.is_finite()) {
            return Err(CameraError::NonFiniteInput);
        }
        let (mut x, mut y) = (xd, yd);
        let mut residual = f32::INFINITY;
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let (fx, fy) = self.apply(x, y);
            let (ex, ey) = (fx - xd, fy - yd);
            residual = libm::fabsf(ex).max(libm::fabsf(ey));
            if residual <= UNDISTORT_TOLERANCE {
                return Ok((x, y));
            }
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
            let drad = self.k1 + r2 * (2.0 * self.k2 + 3.0 * self.k3 * r2);
            let a = radial + 2.0 * x * x * drad + 2.0 * self.p1 * y + 6.0 * self.p2 * x;
            let b = 2.0 * x * y * drad + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
            let c = b;
            let d = radial + 2.0 * y * y * drad + 6.0 * self.p1 * y + 2.0 * self.p2 * x;
            let det = a * d - b * c;
            if !(libm::fabsf(det) > 1e-12) || !det.is_finite() {
                break;
            }
            x -= (d * ex - b * ey) / det;
            y -= (a * ey - c * ex) / det;
            if !(x.is_finite() && y.is_finite()) {
                break;
            }
        }
        let (fx, fy) = self.apply(x, y);
        let last = libm::fabsf(fx - xd).max(libm::fabsf(fy - yd));
        if last <= UNDISTORT_TOLERANCE {
            Ok((x, y))
        } else {
            Err(CameraError::UndistortDiverged {
                residual: if last.is_finite() { last } else { residual },
            })
        }
    }
}

/// Pinhole intrinsics in pixels, plus distortion and the image size they belong to.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Intrinsics {
    /// Focal length along u, pixels.
    pub fx: f32,
    /// Focal length along v, pixels.
    pub fy: f32,
    /// Principal point u, pixels.
    pub cx: f32,
    /// Principal point v, pixels.
    pub cy: f32,
    /// Skew: the camera matrix entry `K[0][1]`, pixels (Bouguet's `alpha_c · fc(1)`).
    pub skew: f32,
    /// Lens distortion.
    pub distortion: Distortion,
    /// Image width in pixels.
    pub width: u16,
    /// Image height in pixels.
    pub height: u16,
}

impl Intrinsics {
    /// Checks every parameter: finite, positive focal lengths, non-empty image.
    pub fn validate(&self) -> Result<(), CameraError> {
        let named = [
            ("fx", self.fx),
            ("fy", self.fy),
            ("cx", self.cx),
            ("cy", self.cy),
            ("skew", self.skew),
            ("k1", self.distortion.k1),
            ("k2", self.distortion.k2),
            ("p1", self.distortion.p1),
            ("p2", self.distortion.p2),
            ("k3", self.distortion.k3),
        ];
        for (name, v) in named {
            if !v.is_finite() {
                return Err(CameraError::NonFinite(name));
            }
        }
        if !(self.fx > 0.0) {
            return Err(CameraError::NonPositiveFocal("fx"));
        }
        if !(self.fy > 0.0) {
            return Err(CameraError::NonPositiveFocal("fy"));
        }
        if self.width == 0 || self.height == 0 {
            return Err(CameraError::EmptyImage);
        }
        Ok(())
    }

    /// Distorted normalised coordinates → pixel.
    pub fn to_pixel(&self, xd: f32, yd: f32) -> [f32; 2] {
        [
            self.fx * xd + self.skew * yd + self.cx,
            self.fy * yd + self.cy,
        ]
    }

    /// The same camera at another image size (a sensor's binned or cropped-and-scaled mode):
    /// focal lengths and skew scale with the size, the principal point keeps its place in the
    /// image (pixel centres at integer coordinates: `c' = (c + ½)·s − ½`), distortion is
    /// unchanged. Errors for a zero size.
    pub fn scaled_to(&self, width: u16, height: u16) -> Result<Intrinsics, CameraError> {
        if width == 0 || height == 0 || self.width == 0 || self.height == 0 {
            return Err(CameraError::EmptyImage);
        }
        let sx = f32::from(width) / f32::from(self.width);
        let sy = f32::from(height) / f32::from(self.height);
        let k = Intrinsics {
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
            skew: self.skew * sx,
            distortion: self.distortion,
            width,
            height,
        };
        k.validate()?;
        Ok(k)
    }

    /// Pixel → distorted normalised coordinates (inverse of [`Intrinsics::to_pixel`]; `fx`, `fy`
    /// are positive by validation).
    pub fn from_pixel(&self, u: f32, v: f32) -> (f32, f32) {
        let yd = (v - self.cy) / self.fy;
        ((u - self.cx - self.skew * yd) / self.fx, yd)
    }
}

/// World-to-camera transform: `X_c = rotation · X_w + translation_mm`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Extrinsics {
    /// Rotation world → camera.
    pub rotation: Mat3,
    /// Translation in mm (the world origin in camera coordinates).
    pub translation_mm: Vec3,
}

impl Extrinsics {
    /// The identity pose: the camera frame is the world frame.
    pub const IDENTITY: Extrinsics = Extrinsics {
        rotation: Mat3::IDENTITY,
        translation_mm: Vec3::ZERO,
    };

    /// Checks that the rotation is proper and everything finite.
    pub fn validate(&self) -> Result<(), CameraError> {
        if !self.rotation.is_finite() {
            return Err(CameraError::NonFinite("rotation"));
        }
        if !self.translation_mm.is_finite() {
            return Err(CameraError::NonFinite("translation"));
        }
        let err = self.rotation.orthonormality_error();
        let det = self.rotation.det();
        if !(err <= 1e-4) || !(det > 0.0) {
            return Err(CameraError::NotARotation {
                orthonormality_error: err,
                det,
            });
        }
        Ok(())
    }
}

/// A ray in world coordinates: `origin_mm + t · direction`, `t ≥ 0`, `|direction| = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Ray {
    /// The camera centre, mm.
    pub origin_mm: Vec3,
    /// Unit direction.
    pub direction: Vec3,
}

/// A validated camera: intrinsics and pose. Built by [`Camera::new`] or deserialisation, both of
/// which validate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CameraParts", into = "CameraParts")]
pub struct Camera {
    intrinsics: Intrinsics,
    extrinsics: Extrinsics,
}

/// The serialised form of a [`Camera`] (validated on the way in).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraParts {
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Extrinsics.
    pub extrinsics: Extrinsics,
}

impl TryFrom<CameraParts> for Camera {
    type Error = CameraError;
    fn try_from(p: CameraParts) -> Result<Self, CameraError> {
        Camera::new(p.intrinsics, p.extrinsics)
    }
}

impl From<Camera> for CameraParts {
    fn from(c: Camera) -> Self {
        CameraParts {
            intrinsics: c.intrinsics,
            extrinsics: c.extrinsics,
        }
    }
}

impl Camera {
    /// Validates and builds a camera.
    pub fn new(intrinsics: Intrinsics, extrinsics: Extrinsics) -> Result<Self, CameraError> {
        intrinsics.validate()?;
        extrinsics.validate()?;
        Ok(Camera {
            intrinsics,
            extrinsics,
        })
    }
    /// The intrinsics.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }
    /// The pose.
    pub fn extrinsics(&self) -> &Extrinsics {
        &self.extrinsics
    }
    /// The camera centre in world coordinates, `−Rᵀ T` (mm).
    pub fn centre_mm(&self) -> Vec3 {
        self.extrinsics
            .rotation
            .transpose_mul_vec(self.extrinsics.translation_mm)
            .scale(-1.0)
    }
    /// World point (mm) → camera coordinates (mm).
    pub fn to_camera(&self, world_mm: Vec3) -> Vec3 {
        self.extrinsics
            .rotation
            .mul_vec(world_mm)
            .add(self.extrinsics.translation_mm)
    }
    /// World point (mm) → pixel `[u, v]` with distortion.
    pub fn project(&self, world_mm: Vec3) -> Result<[f32; 2], CameraError> {
        if !world_mm.is_finite() {
            return Err(CameraError::NonFiniteInput);
        }
        let c = self.to_camera(world_mm);
        if !(c.z > Z_MIN_MM) {
            return Err(CameraError::BehindCamera { z_mm: c.z });
        }
        let (x, y) = (c.x / c.z, c.y / c.z);
        let (xd, yd) = self.intrinsics.distortion.apply(x, y);
        Ok(self.intrinsics.to_pixel(xd, yd))
    }
    /// Distorted pixel → ideal normalised coordinates `(x, y)` (the point `(x, y, 1)` in camera
    /// coordinates).
    pub fn pixel_to_normalized(&self, u: f32, v: f32) -> Result<(f32, f32), CameraError> {
        if !(u.is_finite() && v.is_finite()) {
            return Err(CameraError::NonFiniteInput);
        }
        let (xd, yd) = self.intrinsics.from_pixel(u, v);
        self.intrinsics.distortion.remove(xd, yd)
    }
    /// Distorted pixel → the pixel an ideal (distortion-free) camera would have seen.
    pub fn undistort_pixel(&self, u: f32, v: f32) -> Result<[f32; 2], CameraError> {
        let (x, y) = self.pixel_to_normalized(u, v)?;
        Ok(self.intrinsics.to_pixel(x, y))
    }
    /// Distorted pixel → the world ray through it.
    pub fn back_project(&self, u: f32, v: f32) -> Result<Ray, CameraError> {
        let (x, y) = self.pixel_to_normalized(u, v)?;
        let dir_cam = Vec3::new(x, y, 1.0);
        let dir = self
            .extrinsics
            .rotation
            .transpose_mul_vec(dir_cam)
            .normalized()
            .ok_or(CameraError::NonFiniteInput)?;
        Ok(Ray {
            origin_mm: self.centre_mm(),
            direction: dir,
        })
    }
}

impl StereoRig {
    /// Both cameras at another image size ([`Intrinsics::scaled_to`]); poses and height stay.
    pub fn scaled_to(&self, width: u16, height: u16) -> Result<StereoRig, CameraError> {
        Ok(StereoRig {
            left: Camera::new(
                self.left.intrinsics.scaled_to(width, height)?,
                self.left.extrinsics,
            )?,
            right: Camera::new(
                self.right.intrinsics.scaled_to(width, height)?,
                self.right.extrinsics,
            )?,
            left_height_above_floor_mm: self.left_height_above_floor_mm,
        })
    }

    /// Checks what the camera types cannot: the height above the floor is finite and not
    /// negative, both cameras share one image size, and their centres are apart (a baseline).
    pub fn check(&self) -> Result<(), CameraError> {
        if !(self.left_height_above_floor_mm.is_finite() && self.left_height_above_floor_mm >= 0.0)
        {
            return Err(CameraError::NonFinite("left_height_above_floor_mm"));
        }
        let (l, r) = (&self.left.intrinsics, &self.right.intrinsics);
        if (l.width, l.height) != (r.width, r.height) {
            return Err(CameraError::SizeMismatch);
        }
        if !(self.left.centre_mm().sub(self.right.centre_mm()).norm() > 1.0) {
            return Err(CameraError::NoBaseline);
        }
        Ok(())
    }

    /// The world point seen at pixel `left_px` of the left camera and `right_px` of the right
    /// one: the midpoint of the two rays' closest approach, and that approach's length (mm; 0
    /// for a perfect match, large for pixels that do not see one point). Errors when the rays
    /// are parallel or the point lies behind a camera.
    pub fn triangulate(
        &self,
        left_px: [f32; 2],
        right_px: [f32; 2],
    ) -> Result<(Vec3, f32), CameraError> {
        let a = self.left.back_project(left_px[0], left_px[1])?;
        let b = self.right.back_project(right_px[0], right_px[1])?;
        let (da, db) = (a.direction, b.direction);
        // closest points by cross products (no cancellation for nearly parallel rays, as the
        // two rays of a narrow-baseline rig are): s = ((ob − oa) × db)·c / |c|², c = da × db
        let c = da.cross(db);
        let denom = c.dot(c);
        if !(denom > 1e-12) {
            return Err(CameraError::ParallelRays);
        }
        let ab = b.origin_mm.sub(a.origin_mm);
        let s = ab.cross(db).dot(c) / denom;
        let t = ab.cross(da).dot(c) / denom;
        if !(s > 0.0 && t > 0.0) {
            return Err(CameraError::BehindCamera { z_mm: s.min(t) });
        }
        let pa = a.origin_mm.add(da.scale(s));
        let pb = b.origin_mm.add(db.scale(t));
        Ok((pa.add(pb).scale(0.5), pa.sub(pb).norm()))
    }
}

/// Magic bytes at the start of a rig blob.
pub const RIG_MAGIC: [u8; 4] = *b"GCRG";
/// Version of the rig blob layout; bumped on any change to the serialised types.
pub const RIG_FORMAT_VERSION: u16 = 1;
/// Bytes enough for any rig blob.
pub const RIG_BLOB_MAX_BYTES: usize = 256;

/// A calibrated stereo pair in one world frame, plus the set-up input the thesis asks for: the
/// height of the reference (left) camera above the floor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StereoRig {
    /// The reference camera.
    pub left: Camera,
    /// The second camera.
    pub right: Camera,
    /// Height of the left camera's centre above the floor, mm.
    pub left_height_above_floor_mm: f32,
}

/// Why a rig blob was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum RigBlobError {
    /// The blob does not start with [`RIG_MAGIC`].
    BadMagic,
    /// The blob has another format version.
    Version {
        /// Version found.
        found: u16,
        /// Version this build reads.
        expected: u16,
    },
    /// The blob is truncated or its contents are malformed or invalid (a camera failed
    /// validation).
    Malformed,
    /// Bytes remain after the rig.
    TrailingBytes(usize),
    /// The output buffer is too small.
    BufferTooSmall,
}

impl fmt::Display for RigBlobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RigBlobError::BadMagic => write!(f, "not a gesticam rig blob (bad magic)"),
            RigBlobError::Version { found, expected } => {
                write!(f, "rig blob version {found}, this build reads {expected}")
            }
            RigBlobError::Malformed => write!(f, "rig blob truncated, malformed or invalid"),
            RigBlobError::TrailingBytes(n) => write!(f, "{n} bytes after the rig"),
            RigBlobError::BufferTooSmall => write!(f, "output buffer too small for the rig"),
        }
    }
}

impl core::error::Error for RigBlobError {}

#[derive(Serialize, Deserialize)]
struct BlobHeader {
    magic: [u8; 4],
    version: u16,
}

impl StereoRig {
    /// Serialises as `magic, version, rig` with postcard into `buf`; returns the bytes used.
    pub fn to_postcard(&self, buf: &mut [u8]) -> Result<usize, RigBlobError> {
        let header = BlobHeader {
            magic: RIG_MAGIC,
            version: RIG_FORMAT_VERSION,
        };
        let used = postcard::to_slice(&(header, self), buf)
            .map_err(|_| RigBlobError::BufferTooSmall)?
            .len();
        Ok(used)
    }

    /// Reads a blob written by [`StereoRig::to_postcard`], checking magic, version, every camera,
    /// and that nothing follows.
    pub fn from_postcard(bytes: &[u8]) -> Result<Self, RigBlobError> {
        if bytes.len() < 4 || bytes.get(..4) != Some(&RIG_MAGIC[..]) {
            return Err(RigBlobError::BadMagic);
        }
        let (header, rest): (BlobHeader, &[u8]) =
            postcard::take_from_bytes(bytes).map_err(|_| RigBlobError::Malformed)?;
        if header.version != RIG_FORMAT_VERSION {
            return Err(RigBlobError::Version {
                found: header.version,
                expected: RIG_FORMAT_VERSION,
            });
        }
        let (rig, rest): (StereoRig, &[u8]) =
            postcard::take_from_bytes(rest).map_err(|_| RigBlobError::Malformed)?;
        if !rest.is_empty() {
            return Err(RigBlobError::TrailingBytes(rest.len()));
        }
        if !rig.left_height_above_floor_mm.is_finite() {
            return Err(RigBlobError::Malformed);
        }
        Ok(rig)
    }
}

/// A test rig: two identical 320x240 pinhole cameras (f = 268 px, no distortion), the right
/// one 100 mm to the left camera's right, the left one `floor_mm` above the floor.
#[cfg(test)]
pub(crate) fn parallel_test_rig(floor_mm: f32) -> StereoRig {
    let k = Intrinsics {
        fx: 268.0,
        fy: 268.0,
        cx: 160.0,
        cy: 120.0,
        skew: 0.0,
        distortion: Distortion::default(),
        width: 320,
        height: 240,
    };
    StereoRig {
        left: Camera::new(k, Extrinsics::IDENTITY).unwrap(),
        right: Camera::new(
            k,
            Extrinsics {
                rotation: Mat3::IDENTITY,
                translation_mm: Vec3::new(-100.0, 0.0, 0.0),
            },
        )
        .unwrap(),
        left_height_above_floor_mm: floor_mm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn bouguet_left() -> Intrinsics {
        Intrinsics {
            fx: 536.07,
            fy: 536.02,
            cx: 342.37,
            cy: 235.54,
            skew: 0.0,
            distortion: Distortion::from_array([-0.2651, -0.0467, 0.00183, -0.00031, 0.2523]),
            width: 640,
            height: 480,
        }
    }

    fn rig() -> StereoRig {
        StereoRig {
            left: Camera::new(bouguet_left(), Extrinsics::IDENTITY).unwrap(),
            right: Camera::new(
                bouguet_left(),
                Extrinsics {
                    rotation: Mat3::from_rotation_vector(Vec3::new(0.004, 0.003, -0.004)),
                    translation_mm: Vec3::new(-100.0, 1.2, 0.0),
                },
            )
            .unwrap(),
            left_height_above_floor_mm: 1500.0,
        }
    }

    #[test]
    fn triangulation_returns_the_point_both_pixels_see() {
        let r = rig();
        for p in [
            Vec3::new(0.0, 0.0, 2500.0),
            Vec3::new(-600.0, 400.0, 3000.0),
            Vec3::new(350.0, -500.0, 1800.0),
        ] {
            let (l, rr) = (r.left.project(p).unwrap(), r.right.project(p).unwrap());
            let (q, gap) = r.triangulate(l, rr).unwrap();
            assert!(q.sub(p).norm() < 1.0 && gap < 0.5, "{p:?}: {q:?} gap {gap}");
        }
        // pixels that see no common point: a large gap, reported
        let (_, gap) = r.triangulate([320.0, 100.0], [320.0, 400.0]).unwrap();
        assert!(gap > 50.0, "gap {gap}");
        r.check().unwrap();
        let mut same = r;
        same.right = same.left;
        assert_eq!(same.check(), Err(CameraError::NoBaseline));
        let mut nan = r;
        nan.left_height_above_floor_mm = f32::NAN;
        assert!(nan.check().is_err());
    }

    #[test]
    fn a_scaled_camera_sees_the_same_scene_at_the_scaled_pixels() {
        let full = Camera::new(bouguet_left(), Extrinsics::IDENTITY).unwrap();
        let k = bouguet_left().scaled_to(320, 240).unwrap();
        let half = Camera::new(k, Extrinsics::IDENTITY).unwrap();
        for p in [
            Vec3::new(0.0, 0.0, 2000.0),
            Vec3::new(500.0, -300.0, 2200.0),
        ] {
            let (a, b) = (full.project(p).unwrap(), half.project(p).unwrap());
            // pixel centres: half-size pixel u' covers full-size pixels 2u' and 2u' + 1
            assert!((b[0] - (a[0] - 0.5) / 2.0).abs() < 1e-3, "{a:?} {b:?}");
            assert!((b[1] - (a[1] - 0.5) / 2.0).abs() < 1e-3, "{a:?} {b:?}");
        }
        assert_eq!((k.width, k.height), (320, 240));
        assert_eq!(
            bouguet_left().scaled_to(0, 240),
            Err(CameraError::EmptyImage)
        );
        let r = rig().scaled_to(160, 120).unwrap();
        assert_eq!(r.right.intrinsics().width, 160);
        let mut odd = rig();
        odd.right = Camera::new(k, *odd.right.extrinsics()).unwrap();
        assert_eq!(odd.check(), Err(CameraError::SizeMismatch));
    }

    #[test]
    fn principal_point_projects_to_itself() {
        let cam = Camera::new(bouguet_left(), Extrinsics::IDENTITY).unwrap();
        let p = cam.project(Vec3::new(0.0, 0.0, 1000.0)).unwrap();
        assert_eq!(p, [342.37, 235.54]);
    }

    #[test]
    fn behind_and_nan_are_errors() {
        let cam = Camera::new(bouguet_left(), Extrinsics::IDENTITY).unwrap();
        assert!(matches!(
            cam.project(Vec3::new(0.0, 0.0, -5.0)),
            Err(CameraError::BehindCamera { .. })
        ));
        assert_eq!(
            cam.project(Vec3::new(f32::NAN, 0.0, 5.0)),
            Err(CameraError::NonFiniteInput)
        );
        assert_eq!(
            cam.back_project(f32::INFINITY, 0.0),
            Err(CameraError::NonFiniteInput)
        );
    }

    #[test]
    fn invalid_cameras_are_refused() {
        let mut k = bouguet_left();
        k.fx = 0.0;
        assert_eq!(
            Camera::new(k, Extrinsics::IDENTITY),
            Err(CameraError::NonPositiveFocal("fx"))
        );
        k.fx = f32::NAN;
        assert_eq!(
            Camera::new(k, Extrinsics::IDENTITY),
            Err(CameraError::NonFinite("fx"))
        );
        let mut e = Extrinsics::IDENTITY;
        e.rotation.m[0][0] = 2.0;
        assert!(matches!(
            Camera::new(bouguet_left(), e),
            Err(CameraError::NotARotation { .. })
        ));
        let mut mirror = Extrinsics::IDENTITY;
        mirror.rotation.m[2][2] = -1.0;
        assert!(matches!(
            Camera::new(bouguet_left(), mirror),
            Err(CameraError::NotARotation { .. })
        ));
    }

    #[test]
    fn rig_blob_round_trips_and_rejects_bad_headers() {
        let cam = Camera::new(bouguet_left(), Extrinsics::IDENTITY).unwrap();
        let rig = StereoRig {
            left: cam,
            right: cam,
            left_height_above_floor_mm: 1500.0,
        };
        let mut buf = [0u8; RIG_BLOB_MAX_BYTES];
        let n = rig.to_postcard(&mut buf).unwrap();
        assert_eq!(StereoRig::from_postcard(&buf[..n]), Ok(rig));
        assert_eq!(
            StereoRig::from_postcard(&buf[..n - 1]),
            Err(RigBlobError::Malformed)
        );
        let mut bad = buf;
        bad[0] = b'X';
        assert_eq!(
            StereoRig::from_postcard(&bad[..n]),
            Err(RigBlobError::BadMagic)
        );
        let mut v2 = buf;
        v2[4] = 2;
        assert_eq!(
            StereoRig::from_postcard(&v2[..n]),
            Err(RigBlobError::Version {
                found: 2,
                expected: 1
            })
        );
        assert_eq!(
            StereoRig::from_postcard(&buf[..n + 1]),
            Err(RigBlobError::TrailingBytes(1))
        );
        let mut tiny = [0u8; 8];
        assert_eq!(
            rig.to_postcard(&mut tiny),
            Err(RigBlobError::BufferTooSmall)
        );
    }
}
