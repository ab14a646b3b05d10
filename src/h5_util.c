/* h5_util.c: HDF5 attributes, fixed and growing datasets (see h5_util.h). */
#include "h5_util.h"

#include <string.h>

static hid_t attr_create(hid_t obj, const char *name, hid_t file_type, hid_t space)
{
    if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
    return H5Acreate2(obj, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT);
}

void h5_attr_string(hid_t obj, const char *name, const char *value)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, strlen(value) + 1);
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = attr_create(obj, name, type, space);
    H5Awrite(a, type, value);
    H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
}

void h5_attr_double(hid_t obj, const char *name, double v)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = attr_create(obj, name, H5T_IEEE_F64LE, space);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    H5Sclose(space);
}

void h5_attr_int(hid_t obj, const char *name, long long v)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a = attr_create(obj, name, H5T_STD_I64LE, space);
    H5Awrite(a, H5T_NATIVE_LLONG, &v);
    H5Aclose(a);
    H5Sclose(space);
}

static void describe(hid_t ds, const h5_column *c)
{
    h5_attr_string(ds, "units", c->units);
    h5_attr_string(ds, "description", c->description);
}

hid_t h5_growing_create(hid_t loc, const h5_column *c, int n_cols, hsize_t chunk_rows)
{
    if (c->cols >= 0) n_cols = c->cols;
    const int rank = n_cols > 0 ? 2 : 1;
    hsize_t dims[2] = {0, (hsize_t)n_cols}, maxdims[2] = {H5S_UNLIMITED, (hsize_t)n_cols};
    hsize_t chunk[2] = {chunk_rows, (hsize_t)(n_cols > 0 ? n_cols : 1)};
    hid_t space = H5Screate_simple(rank, dims, maxdims);
    hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(plist, rank, chunk);
    hid_t ds = H5Dcreate2(loc, h5_column_leaf(c), h5_file_type(c->type), space, H5P_DEFAULT, plist, H5P_DEFAULT);
    H5Pclose(plist);
    H5Sclose(space);
    if (ds >= 0) describe(ds, c);
    return ds;
}

int h5_growing_write(hid_t ds, int n_cols, hsize_t row0, int n_rows, hid_t mem_type, const void *data,
                     hsize_t stride, hsize_t col)
{
    hsize_t dims[2] = {row0 + (hsize_t)n_rows, (hsize_t)n_cols};
    if (H5Dset_extent(ds, dims) < 0) return -1;
    hid_t fspace = H5Dget_space(ds);
    hsize_t start[2] = {row0, 0}, count[2] = {(hsize_t)n_rows, (hsize_t)n_cols};
    H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, count, NULL);
    hid_t mspace;
    if (n_cols > 0) {
        mspace = H5Screate_simple(2, count, NULL);
    } else {
        hsize_t mdim[2] = {(hsize_t)n_rows, stride}, mstart[2] = {0, col}, mcount[2] = {(hsize_t)n_rows, 1};
        mspace = H5Screate_simple(2, mdim, NULL);
        H5Sselect_hyperslab(mspace, H5S_SELECT_SET, mstart, NULL, mcount, NULL);
    }
    herr_t rc = H5Dwrite(ds, mem_type, mspace, fspace, H5P_DEFAULT, data);
    H5Sclose(mspace);
    H5Sclose(fspace);
    return rc < 0 ? -1 : 0;
}

int h5_write_fixed(hid_t loc, const h5_column *c, int rank, const hsize_t *dims, const double *data)
{
    const char *name = h5_column_leaf(c);
    if (H5Lexists(loc, name, H5P_DEFAULT) > 0) H5Ldelete(loc, name, H5P_DEFAULT);
    hid_t sp = H5Screate_simple(rank, dims, NULL);
    hid_t ds = H5Dcreate2(loc, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    int rc = ds < 0 || H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0 ? -1 : 0;
    if (ds >= 0) {
        describe(ds, c);
        H5Dclose(ds);
    }
    H5Sclose(sp);
    return rc;
}

hid_t h5_group_open_or_create(hid_t loc, const char *name)
{
    return H5Lexists(loc, name, H5P_DEFAULT) > 0 ? H5Gopen2(loc, name, H5P_DEFAULT)
                                                 : H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
}
