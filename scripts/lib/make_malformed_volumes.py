#!/usr/bin/env python3
"""Writes the malformed-volume corpus (tests/malformed/volumes/) and its expectations
(cases.json): truncated, wrong-dimension, NaN-spacing and huge-size NIfTI / NRRD / MetaImage
files and DICOM folders. Each case names the substring its one-line error must contain.
  scripts/lib/make_malformed_volumes.py REPO_ROOT
The DICOM slices come from the fuzz seed corpus (fuzz/corpus/fuzz_volume_dicom/dicom_3_slices,
written by the project's own DICOM writer)."""
import gzip, json, math, os, shutil, struct, sys

root = sys.argv[1]
out = os.path.join(root, "tests", "malformed", "volumes")
shutil.rmtree(out, ignore_errors=True)
os.makedirs(out)
cases = []

def case(name, data, expect, why):
    path = os.path.join(out, name)
    if isinstance(data, dict):  # a folder
        os.makedirs(path)
        for f, b in data.items():
            open(os.path.join(path, f), "wb").write(b)
    else:
        open(path, "wb").write(data)
    cases.append({"path": name, "expect": expect, "why": why})

# --- NIfTI-1 (.nii): 348-byte header, vox_offset 352
def nifti(dims=(4, 3, 3), ndim=3, pixdim=(0.5, 0.6, 0.7), datatype=4, bitpix=16, data=None, vox_offset=352.0):
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    d = [ndim] + list(dims) + [1] * (7 - len(dims))
    struct.pack_into("<8h", h, 40, *d)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1.0, *pixdim, 1.0, 1.0, 1.0, 1.0)
    struct.pack_into("<f", h, 108, vox_offset)
    struct.pack_into("<ff", h, 112, 1.0, 0.0)
    struct.pack_into("<hh", h, 252, 1, 0)  # qform_code scanner, no sform
    h[344:348] = b"n+1\0"
    n = 1
    for x in dims:
        n *= max(x, 1)
    if data is None:
        data = struct.pack("<%dh" % n, *([300] * n)) if n < 10**6 else b""
    return bytes(h) + b"\0\0\0\0" + data

good = nifti()
case("nifti_truncated_header.nii", good[:200], "not a readable NIfTI", "header cut at 200 of 348 bytes")
case("nifti_truncated_data.nii", good[:352 + 40], "truncated file", "voxel data cut short")
case("nifti_nan_spacing.nii", nifti(pixdim=(math.nan, 0.6, 0.7)), "spacing", "pixdim[1] is NaN")
case("nifti_zero_spacing.nii", nifti(pixdim=(0.5, 0.0, 0.7)), "spacing", "pixdim[2] is 0")
case("nifti_huge_dims.nii", nifti(dims=(30000, 30000, 30000), data=b"\0" * 64), "more than the limit", "2.7e13 voxels declared in a tiny file")
case("nifti_2d.nii", nifti(dims=(4, 3), ndim=2, data=struct.pack("<12h", *([1] * 12))), "3-D volume is needed", "a 2-D image")
case("nifti_4d.nii", nifti(dims=(4, 3, 3, 2), ndim=4, data=struct.pack("<72h", *([1] * 72))), "single 3-D volume", "four dimensions")
case("nifti_negative_dim.nii", nifti(dims=(4, -3, 3), data=b"\0" * 64), "dim[2] = -3", "dim[2] negative")
case("nifti_bad_datatype.nii", nifti(datatype=1234, bitpix=16), "corrupt NIfTI header", "datatype code that does not exist")
case("nifti_rgb.nii", nifti(datatype=128, bitpix=24, data=b"\1" * (36 * 3)), "scalar", "RGB voxels, not a CT")
case("nifti_empty.nii", b"", "empty", "zero-byte file")
nan_q = bytearray(good)
struct.pack_into("<f", nan_q, 260, math.nan)  # quatern_c
case("nifti_nan_qform.nii", bytes(nan_q), "qform", "a NaN quaternion (ITK's vnl aborted on it)")
bad_size = bytearray(good)
struct.pack_into("<I", bad_size, 0, 0xFFFF015C)  # the low half says 348, the field does not
case("nifti_bad_sizeof_hdr.nii", bytes(bad_size), "not a NIfTI header", "sizeof_hdr neither 348 nor 540 (the NIfTI library guessed on and vnl aborted)")
huge_q = bytearray(good)
struct.pack_into("<f", huge_q, 256, 1e30)  # quatern_b: finite, but b*b overflows a float
case("nifti_huge_quaternion.nii", bytes(huge_q), "is not a rotation", "a quaternion of length 1e30 (vnl aborted on the NaN direction)")
singular = bytearray(good)
struct.pack_into("<hh", singular, 252, 0, 1)  # sform only, and its 3x3 all zero
case("nifti_singular_sform.nii", bytes(singular), "sform is singular", "an sform mapping every direction to nothing")
def nifti_mixed_order_nan_qform():
    """sizeof_hdr little endian, every other field big endian: the NIfTI library goes by dim[0]."""
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into(">8h", h, 40, 3, 4, 3, 3, 1, 1, 1, 1)
    struct.pack_into(">hh", h, 70, 4, 16)
    struct.pack_into(">8f", h, 76, 1.0, 0.5, 0.6, 0.7, 1.0, 1.0, 1.0, 1.0)
    struct.pack_into(">f", h, 108, 352.0)
    struct.pack_into(">ff", h, 112, 1.0, 0.0)
    struct.pack_into(">hh", h, 252, 1, 0)
    struct.pack_into(">f", h, 260, math.nan)
    h[344:348] = b"n+1\0"
    return bytes(h) + b"\0\0\0\0" + struct.pack(">36h", *([300] * 36))
case("nifti_mixed_byte_order_nan_qform.nii", nifti_mixed_order_nan_qform(), "qform",
     "a NaN quaternion in a header whose byte order only dim[0] tells (vnl aborted)")
denormal = bytearray(good)
struct.pack_into("<hh", denormal, 252, 0, 1)
struct.pack_into("<12f", denormal, 280, 0.5, 0, 0, 0, 0, 0.6, 1e-42, 0, 0, 1e-40, 0.7, 0)
case("nifti_denormal_sform.nii", bytes(denormal), "denormal", "an sform holding denormal floats (vnl's SVD never converged: a hang)")
gz = gzip.compress(good, mtime=0)
case("nifti_truncated_gzip.nii.gz", gz[: len(gz) // 2], "not a readable NIfTI", "gzip stream cut in half")
case("nifti_gzip_short_data.nii.gz", gzip.compress(good[:352 + 20], mtime=0), "truncated", "a well-formed gzip of a short NIfTI")
case("nifti_gzip_huge_dims.nii.gz", gzip.compress(nifti(dims=(20000, 20000, 20000), data=b"\0" * 64), mtime=0), "more than the limit", "huge sizes behind gzip")

# --- NRRD
def nrrd(sizes="4 3 3", dimension=3, spacing="(0.5,0,0) (0,0.6,0) (0,0,0.7)", encoding="raw", data=None, type_="short", extra=""):
    head = ("NRRD0004\ntype: %s\ndimension: %d\nspace: left-posterior-superior\nsizes: %s\n"
            "space directions: %s\nspace origin: (0,0,0)\nendian: little\nencoding: %s\n%s\n" %
            (type_, dimension, sizes, spacing, encoding, extra))
    if data is None:
        data = struct.pack("<36h", *([300] * 36))
    return head.encode() + data

case("nrrd_truncated_data.nrrd", nrrd()[:-30], "truncated file", "voxel data cut short")
case("nrrd_nan_spacing.nrrd", nrrd(spacing="(nan,0,0) (0,0.6,0) (0,0,0.7)"), "corrupt NRRD header", "a NaN space direction")
case("nrrd_huge_sizes_gzip.nrrd", nrrd(sizes="100000 100000 100000", encoding="gzip", data=gzip.compress(b"\0" * 100, mtime=0)),
     "more than the limit", "10^15 voxels declared, gzip data")
case("nrrd_huge_sizes_raw.nrrd", nrrd(sizes="100000 100000 100000"), "more than the limit", "10^15 voxels declared, 72 bytes of raw data")
case("nrrd_wrong_size_count.nrrd", nrrd(sizes="4 3"), "corrupt NRRD header", "two sizes for three dimensions")
case("nrrd_2d.nrrd", nrrd(sizes="4 9", dimension=2, spacing="(0.5,0) (0,0.6)").replace(b"space: left-posterior-superior\n", b"").replace(b"space origin: (0,0,0)\n", b""),
     "corrupt NRRD header", "a 2-D image")
case("nrrd_not_nrrd.nrrd", b"this is not a NRRD file\n" * 4, "not a readable NRRD", "no NRRD magic")
case("nrrd_missing_data_file.nhdr", nrrd(encoding="raw", data=b"", extra="data file: does_not_exist.raw\n"), "corrupt NRRD header", "detached data file missing")
case("nrrd_bad_type.nrrd", nrrd(type_="quaternion"), "corrupt NRRD header", "a type NRRD does not have")

# --- MetaImage
def mha(dimsize="4 3 3", spacing="0.5 0.6 0.7", etype="MET_SHORT", ndims=3, data=None, compressed=False):
    head = "ObjectType = Image\nNDims = %d\nDimSize = %s\nElementSpacing = %s\n" % (ndims, dimsize, spacing)
    if compressed:
        head += "CompressedData = True\n"
    head += "ElementType = %s\nElementDataFile = LOCAL\n" % etype
    if data is None:
        data = struct.pack("<36h", *([300] * 36))
    return head.encode() + data

case("mha_truncated.mha", mha()[:-20], "truncated file", "voxel data cut short")
case("mha_nan_spacing.mha", mha(spacing="nan 0.6 0.7"), "corrupt MetaImage header", "ElementSpacing NaN")
case("mha_huge_dimsize.mha", mha(dimsize="50000 50000 50000", compressed=True, data=b"x" * 50), "more than the limit", "1.25e14 voxels declared")
case("mha_bad_element_type.mha", mha(etype="MET_NONSENSE"), "unsupported pixel type", "an element type MetaImage does not have")
case("mha_overlong_key.mha", mha().replace(b"ElementType", b"X" * 300 + b" = 1\nElementType", 1), "a key of 300 characters",
     "a 300-character key (MetaIO's strcpy into 255 bytes aborted)")
case("mha_binary_header.mha", mha().replace(b"NDims = 3", b"NDims = 3\x00\xb6\xb6", 1), "non-text byte", "binary garbage inside the header")
case("mha_zero_dimsize.mha", mha(dimsize="4 0 3"), "zero size along axis 1", "a zero size")
case("mha_file_pattern_step_0.mha", mha().replace(b"ElementDataFile = LOCAL", b"ElementDataFile = slice%03d.raw 1 3 0", 1),
     "file patterns ('%') are not supported", "a slice-file pattern with step 0 (MetaIO divided by it: SIGFPE)")
case("mha_huge_ndims.mha", mha().replace(b"NDims = 3", b"NDims = 359999999999999998", 1), "NDims must be one whole number",
     "NDims of 3.6e17 (MetaIO read numbers for minutes)")

# --- DICOM folders, from the seed's three slices
seed = open(os.path.join(root, "fuzz", "corpus", "fuzz_volume_dicom", "dicom_3_slices"), "rb").read()[:-1]
slices, cur, i = [], bytearray(), 0
while i < len(seed):
    c = seed[i]
    if c == 0x5C and len(slices) < 2:
        if seed[i + 1] == 0x5C:
            cur.append(0x5C); i += 2; continue
        slices.append(bytes(cur)); cur = bytearray(); i += 2; continue
    cur.append(c); i += 1
slices.append(bytes(cur))
assert len(slices) == 3 and all(s[128:132] == b"DICM" for s in slices), "seed layout changed"

def dicom_folder(mutate_index, mutate):
    return {"slice%d.dcm" % k: (mutate(s) if k == mutate_index else s) for k, s in enumerate(slices)}

case("dicom_truncated_pixels", dicom_folder(1, lambda s: s[:-10]), "slice1.dcm': corrupt or truncated DICOM element (7fe0,0010)", "one slice's pixel data cut short")
case("dicom_truncated_header", dicom_folder(2, lambda s: s[:200]), "slice2.dcm': corrupt or truncated DICOM", "one slice cut inside its header")
def meta_end(s):
    """Offset of the first element after the meta group (explicit VR little endian)."""
    p = 132
    while struct.unpack_from("<H", s, p)[0] == 2:
        vr = bytes(s[p + 4:p + 6])
        p += (12 + struct.unpack_from("<I", s, p + 8)[0]) if vr in (b"OB", b"UN", b"UT", b"SQ", b"OW") else (8 + struct.unpack_from("<H", s, p + 6)[0])
    return p
def huge_length(s):
    b = bytearray(s)
    # The first element after the meta group (the writer's data set is implicit VR little
    # endian: tag, 32-bit length): give it a 1.2 GB length.
    struct.pack_into("<I", b, meta_end(s) + 4, 1263814960)
    return bytes(b)
case("dicom_huge_element_length", dicom_folder(0, huge_length), "declares 1263814960 bytes", "an element declaring 1.2 GB in a small file")
def bad_vr(s):
    b = bytearray(s)
    b[148:150] = b"O/"  # the VR of (0002,0001), the meta group's second element
    return bytes(b)
case("dicom_huge_trailing_element", dicom_folder(0, lambda s: s + struct.pack("<HHI", 0xfffc, 0xfffc, 1398079488) + b"\0" * 32),
     "(fffc,fffc)", "an element after the pixel data declaring 1.4 GB (GDCM allocated it)")
case("dicom_bad_item_tag", dicom_folder(2, lambda s: s + struct.pack("<HHI", 0xfffe, 0xffff, 0x4d4d4d4d) + b"M" * 8),
     "is no item or delimiter", "a tag (fffe,ffff) with a garbage length (GDCM allocated 1.3 GB from such a file)")
case("dicom_invalid_vr", dicom_folder(0, bad_vr), "not a value representation", "a meta element with VR 'O/' (GDCM asserts on it)")
case("dicom_no_dicom_files", {"README.txt": b"scan exported by hand\n" * 8}, "README.txt': corrupt or truncated DICOM element", "a folder without DICOM files")
case("dicom_single_slice", {"slice0.dcm": slices[0]}, "single 2-D slice", "one slice only")

# Found by fuzz_volume_dicom reading in-process: GDCM asserts (aborts) or crashes on these.
def find_implicit(s, group, element):
    """Offset of a top-level element of the implicit-VR data set after the meta group."""
    p = meta_end(s)
    while p + 8 <= len(s):
        g, e, n = struct.unpack_from("<HHI", s, p)
        if (g, e) == (group, element):
            return p
        p += 8 + (0 if n == 0xFFFFFFFF else n)
    raise AssertionError("no (%04x,%04x) in the seed slice" % (group, element))
def long_meta(s):
    b = bytearray(s)
    struct.pack_into("<I", b, 140, len(s))  # (0002,0000) group length: more than the file holds
    return bytes(b)
case("dicom_meta_longer_than_file", dicom_folder(0, long_meta), "group 0002 declares", "the meta group's length runs past the end of the file")
case("dicom_ends_in_meta", dicom_folder(1, lambda s: s[:meta_end(s)]), "ends inside its file meta information", "a slice that is only its meta group")
case("dicom_trailing_bytes", dicom_folder(2, lambda s: s + b"\x10\x00\x20"), "are no complete element", "three stray bytes after the last element")
case("dicom_meta_without_preamble", {"slice0.dcm": struct.pack("<HHI", 2, 0, 0), "slice1.dcm": slices[1]}, "not a value representation",
     "a group 0002 without preamble in implicit VR")
def us_value(group, element, value):
    """Sets a top-level 2-byte unsigned (US) element of the data set to value."""
    def mutate(s):
        b = bytearray(s)
        struct.pack_into("<H", b, find_implicit(s, group, element) + 8, value)
        return bytes(b)
    return mutate
case("dicom_samples_per_pixel", dicom_folder(0, us_value(0x0028, 0x0002, 2)), "Samples per Pixel", "two samples per pixel")
case("dicom_signed_one_bit_pixels", dicom_folder(0, us_value(0x0028, 0x0100, 1)), "Bits Allocated",
     "a signed 1-bit pixel (GDCM asserts in PixelFormat::GetScalarType on it)")
case("dicom_pixel_representation_3", dicom_folder(1, us_value(0x0028, 0x0103, 3)), "Pixel Representation",
     "pixel representation 3, GDCM's private code for a 32-bit float, on 16-bit pixels (GDCM asserts)")
def narrow_rescale(s):
    b = bytearray(us_value(0x0028, 0x0101, 7)(s))  # 7 bits stored of 16
    p = find_implicit(s, 0x0028, 0x1052)
    assert struct.unpack_from("<I", b, p + 4)[0] == 2, "the seed's intercept is no longer 2 bytes"
    b[p + 8:p + 10] = b"1 "  # Rescale Intercept 1: the rescaled range fits 8 bits
    return bytes(b)
case("dicom_rescale_onto_narrower_type", dicom_folder(1, narrow_rescale), "a narrower type than the 16-bit pixels",
     "7 bits stored in 16 with intercept 1 (ITK's GDCMImageIO asserts: pixel type larger than output type)")
def drop_pixel_representation(s):
    b = bytearray(s)
    struct.pack_into("<H", b, find_implicit(s, 0x0028, 0x0103) + 2, 0x0174)  # retag it as another element
    return bytes(b)
case("dicom_no_pixel_representation", dicom_folder(2, drop_pixel_representation), "no (0028,0103) Pixel Representation",
     "a slice without the required Pixel Representation")
def duplicate_position(s):
    p = find_implicit(s, 0x0020, 0x0032)
    end = p + 8 + struct.unpack_from("<I", s, p + 4)[0]
    return s[:end] + struct.pack("<HHI", 0x0020, 0x0032, 8) + b"-9\\5\\2 " + s[end:]
case("dicom_duplicate_position", dicom_folder(0, duplicate_position), "ascending tag order",
     "Image Position (Patient) twice in one slice (GDCM keeps the first; it then ordered by instance number and crashed)")
def open_pixels(s):
    b = bytearray(s)
    struct.pack_into("<I", b, find_implicit(s, 0x7FE0, 0x0010) + 4, 0xFFFFFFFF)
    return bytes(b)
case("dicom_encapsulated_without_items", dicom_folder(1, open_pixels), "only items and their delimiter belong",
     "undefined-length pixel data holding raw pixels instead of items")
def recognition_code(s):
    p = meta_end(s)
    return s[:p] + struct.pack("<HHI", 0x0008, 0x0010, 8) + b"NOT-ACR " + s[p:]
case("dicom_recognition_code", dicom_folder(2, recognition_code), "Recognition Code", "a retired recognition code that is not ACR-NEMA")
case("dicom_same_position", {"slice0.dcm": slices[0], "slice0_copy.dcm": slices[0], "slice1.dcm": slices[1]}, "lie at the same position",
     "two slices at one position (GDCM's instance-number ordering then crashed)")

json.dump({"generator": "scripts/lib/make_malformed_volumes.py", "cases": cases}, open(os.path.join(root, "tests", "malformed", "cases.json"), "w"), indent=1)
print("%d cases in %s" % (len(cases), out))
