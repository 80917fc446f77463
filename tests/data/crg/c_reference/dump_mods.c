/* dump_mods.c: reference outputs of the ASAM OpenCRG C library (baselib) for one CRG file,
 * modifiers APPLIED as applications of the library apply them ("mods"): the library's
 * default modifiers (set by crgDataSetCreate) or, if the file has a $ROAD_CRG_MODS block,
 * the file's, completed by crgCheck, then crgDataSetModifiersApply; options as the
 * file / library default them.
 *
 * usage: dump_mods <file.crg> <out.txt>
 *
 * Call sequence (as c-api/demo/Simple):
 *   crgLoaderReadFile -> crgCheck -> crgDataSetModifiersApply
 *   -> crgContactPointCreate -> crgEvaluv2xy / crgEvaluv2z / crgEvaluv2pk / crgEvalxy2uv /
 *   crgEvalxy2z
 *
 * Output lines (numbers %.15g, NaN as "NaN", outputs of a failed call as "ERR"):
 *   "  u=.. v=.. x=.. y=.. z=.. phi=.."         (uv samples: uv2xy, uv2z, uv2pk heading)
 *   "  u=.. v=.. x=.. y=.. u2=.. v2=.. z=.."    (xy samples: (x,y)=uv2xy(u,v), then
 *                                                xy2uv(x,y) -> u2,v2 and xy2z(x,y) -> z)
 *   "LOAD FAILED" if crgLoaderReadFile fails. Lines starting with '#' are comments.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "crgBaseLib.h"

/* uv grid: NU_UV values from umin-1 to umax+1, NV_UV from vmin-0.5 to vmax+0.5 */
#define NU_UV 41
#define NV_UV 11
/* xy grid: NU_XY cell midpoints in [umin,umax], NV_XY interior points of (vmin,vmax) */
#define NU_XY 40
#define NV_XY 9

static void num( FILE *f, const char *key, int ok, double d )
{
    if ( !ok )
        fprintf( f, " %s=ERR", key );
    else if ( isnan( d ) )
        fprintf( f, " %s=NaN", key );
    else
        fprintf( f, " %s=%.15g", key, d );
}

int main( int argc, char **argv )
{
    int    id, cp, i, j, okCheck;
    double umin, umax, vmin, vmax;
    FILE  *out;

    if ( argc != 3 )
    {
        fprintf( stderr, "usage: %s <file.crg> <out.txt>\n", argv[0] );
        return 2;
    }
    if ( !( out = fopen( argv[2], "w" ) ) )
    {
        perror( argv[2] );
        return 2;
    }
    crgMsgSetLevel( dCrgMsgLevelWarn );

    fprintf( out, "# OpenCRG C baselib reference, default + file modifiers applied (mods)\n" );
    fprintf( out, "# file: %s\n", argv[1] );

    if ( ( id = crgLoaderReadFile( argv[1] ) ) <= 0 )
    {
        fprintf( out, "LOAD FAILED\n" );
        fclose( out );
        return 1;
    }

    /* crgCheck completes the modifier list (crgCheckMods: refpoint u/v fraction 0, ...);
       an application stops if it fails (c-api/demo/Simple); we say so and stop too */
    okCheck = crgCheck( id );
    fprintf( out, "# crgCheck: %s\n", okCheck ? "ok" : "FAILED" );
    if ( !okCheck )
    {
        fprintf( out, "CHECK FAILED\n" );
        fclose( out );
        return 1;
    }

    crgDataSetModifiersApply( id );

    if ( ( cp = crgContactPointCreate( id ) ) < 0 )
    {
        fprintf( out, "# crgContactPointCreate FAILED\nLOAD FAILED\n" );
        fclose( out );
        return 1;
    }

    crgDataSetGetURange( id, &umin, &umax );
    crgDataSetGetVRange( id, &vmin, &vmax );
    fprintf( out, "# u range: %.12g %.12g\n# v range: %.12g %.12g\n", umin, umax, vmin, vmax );

    fprintf( out, "# uv samples: u v -> uv2xy x y, uv2z z, uv2pk phi\n" );
    for ( i = 0; i < NU_UV; i++ )
    {
        double u = ( umin - 1.0 ) + ( umax - umin + 2.0 ) * i / ( NU_UV - 1 );
        for ( j = 0; j < NV_UV; j++ )
        {
            double v = ( vmin - 0.5 ) + ( vmax - vmin + 1.0 ) * j / ( NV_UV - 1 );
            double x = NAN, y = NAN, z = NAN, phi = NAN, curv = NAN;
            int okxy = crgEvaluv2xy( cp, u, v, &x, &y );
            int okz  = crgEvaluv2z( cp, u, v, &z );
            int okpk = crgEvaluv2pk( cp, u, v, &phi, &curv );
            fprintf( out, " " );
            num( out, "u", 1, u );
            num( out, "v", 1, v );
            num( out, "x", okxy, x );
            num( out, "y", okxy, y );
            num( out, "z", okz, z );
            num( out, "phi", okpk, phi );
            fprintf( out, "\n" );
        }
    }

    fprintf( out, "# xy samples: u v -> uv2xy x y -> xy2uv u2 v2, xy2z z\n" );
    for ( i = 0; i < NU_XY; i++ )
    {
        double u = umin + ( umax - umin ) * ( i + 0.5 ) / NU_XY;
        for ( j = 0; j < NV_XY; j++ )
        {
            double v = vmin + ( vmax - vmin ) * ( j + 1.0 ) / ( NV_XY + 1 );
            double x = NAN, y = NAN, u2 = NAN, v2 = NAN, z = NAN;
            int okxy = crgEvaluv2xy( cp, u, v, &x, &y );
            int okuv = 0, okz = 0;
            if ( okxy )
            {
                okuv = crgEvalxy2uv( cp, x, y, &u2, &v2 );
                okz  = crgEvalxy2z( cp, x, y, &z );
            }
            fprintf( out, " " );
            num( out, "u", 1, u );
            num( out, "v", 1, v );
            num( out, "x", okxy, x );
            num( out, "y", okxy, y );
            num( out, "u2", okuv, u2 );
            num( out, "v2", okuv, v2 );
            num( out, "z", okz, z );
            fprintf( out, "\n" );
        }
    }

    crgContactPointDelete( cp );
    crgDataSetRelease( id );
    crgMemRelease();
    fclose( out );
    return 0;
}
