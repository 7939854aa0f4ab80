//! The `.npy` reader on hand-built arrays: every dtype, both orders, the header variants numpy
//! writes, and each way a file can be wrong. (Files written by numpy itself are read in
//! `tests/npz_numpy.rs` when `VLNBOUND_PYTHON` is set.)

use super::*;

fn npy(major: u8, header: &str, body: &[u8]) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&[major, 0]);
    if major == 1 {
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    }
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(body);
    out
}

fn read(bytes: &[u8]) -> Result<NpyArray, String> {
    parse_npy(Path::new("/d/s.npz"), "pred_bbox", bytes).map_err(|e| e.to_string())
}

fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn every_dtype_round_trips_through_the_writer() {
    let arrays = [
        NpyArray { shape: vec![2, 3], data: NpyData::F64(vec![0.5, -1.0, 2.25, 1e-300, f64::MAX, -0.0]) },
        NpyArray { shape: vec![4], data: NpyData::F32(vec![0.83, 1.0, 0.0, f32::MIN_POSITIVE]) },
        NpyArray { shape: vec![3], data: NpyData::I64(vec![i64::MIN, 0, i64::MAX]) },
        NpyArray { shape: vec![1, 2], data: NpyData::I32(vec![-7, 7]) },
        NpyArray { shape: vec![0, 6], data: NpyData::F64(vec![]) },
        NpyArray { shape: vec![], data: NpyData::I64(vec![42]) },
    ];
    for a in arrays {
        let bytes = a.to_bytes();
        // np.save pads the header so that the data starts on a 64-byte boundary.
        let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        assert_eq!((10 + header_len) % 64, 0, "{}", a.descr());
        assert_eq!(bytes[10 + header_len - 1], b'\n');
        assert_eq!(read(&bytes).unwrap(), a);
    }
}

#[test]
fn header_variants_numpy_writes_are_read() {
    let body = f64_bytes(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    for header in [
        "{'descr': '<f8', 'fortran_order': False, 'shape': (1, 6), }          \n",
        "{\"descr\": \"<f8\", \"fortran_order\": False, \"shape\": (1,6)}\n",
        "{'shape': (1, 6), 'fortran_order': False, 'descr': '<f8'}",
    ] {
        for major in [1, 2, 3] {
            let a = read(&npy(major, header, &body)).unwrap_or_else(|e| panic!("{header:?} v{major}: {e}"));
            assert_eq!(a.shape, [1, 6]);
            assert_eq!(a.floats().unwrap(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        }
    }
}

#[test]
fn fortran_order_is_converted_to_row_major() {
    // The 2 x 3 matrix [[0, 1, 2], [10, 11, 12]] stored column by column.
    let body = f64_bytes(&[0.0, 10.0, 1.0, 11.0, 2.0, 12.0]);
    let a = read(&npy(1, "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }\n", &body)).unwrap();
    assert_eq!(a.floats().unwrap(), [0.0, 1.0, 2.0, 10.0, 11.0, 12.0]);
    // 2 x 2 x 2: element (i, j, k) = 100 i + 10 j + k, Fortran offset i + 2 j + 4 k.
    let mut fortran = [0i64; 8];
    for (i, j, k) in (0..8).map(|n| (n / 4, (n / 2) % 2, n % 2)) {
        fortran[i + 2 * j + 4 * k] = (100 * i + 10 * j + k) as i64;
    }
    let body: Vec<u8> = fortran.iter().flat_map(|v| v.to_le_bytes()).collect();
    let a = read(&npy(1, "{'descr': '<i8', 'fortran_order': True, 'shape': (2, 2, 2), }\n", &body)).unwrap();
    assert_eq!(a.ints().unwrap(), [0, 1, 10, 11, 100, 101, 110, 111]);
}

#[test]
fn ints_and_floats_do_not_mix() {
    let a = NpyArray { shape: vec![1], data: NpyData::I32(vec![3]) };
    assert_eq!((a.ints(), a.floats()), (Some(vec![3]), None));
    let a = NpyArray { shape: vec![1], data: NpyData::F32(vec![0.5]) };
    assert_eq!((a.ints(), a.floats()), (None, Some(vec![0.5])));
}

#[test]
fn each_malformation_is_named() {
    let ok_header = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }\n";
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (b"PK\x03\x04 not npy".to_vec(), "no \\x93NUMPY magic"),
        (npy(4, ok_header, &f64_bytes(&[1.0, 2.0])), "format version 4"),
        (npy(1, ok_header, &f64_bytes(&[1.0]))[..20].to_vec(), "truncated .npy header"),
        (npy(1, ok_header, &f64_bytes(&[1.0])), "needs 16 bytes of data, found 8"),
        (npy(1, ok_header, &f64_bytes(&[1.0, 2.0, 3.0])), "needs 16 bytes of data, found 24"),
        (npy(1, &ok_header.replace("<f8", ">f8"), &[0; 16]), "big-endian dtype `>f8`"),
        (npy(1, &ok_header.replace("<f8", "<U7"), &[0; 56]), "string dtype `<U7`"),
        (npy(1, &ok_header.replace("<f8", "|O"), &[0; 16]), "object dtype `|O`"),
        (npy(1, &ok_header.replace("<f8", "|b1"), &[0; 2]), "dtype `|b1` is not one of"),
        (npy(1, &ok_header.replace("'shape'", "'size'"), &[0; 16]), "unexpected key `size`"),
        (npy(1, "{'descr': '<f8', 'shape': (2,), }\n", &[0; 16]), "no `fortran_order`"),
        (npy(1, &ok_header.replace("False", "Nope"), &[0; 16]), "expected True or False"),
        (npy(1, &ok_header.replace("(2,)", "(2, x)"), &[0; 16]), "bad dimension"),
        (npy(1, &ok_header.replace("'<f8'", "'<f8"), &[0; 16]), "malformed .npy header"),
        (npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} junk\n", &[0; 16]), "unexpected `junk`"),
    ];
    for (bytes, expected) in cases {
        let e = read(&bytes).unwrap_err();
        assert!(e.starts_with("/d/s.npz: array `pred_bbox`: "), "{e}");
        assert!(e.contains(expected), "expected {expected:?} in {e}");
    }
}
